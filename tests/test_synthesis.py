"""Tests for cfs_support.synthesis: weights and generalized plant (thesis 6.4-6.5, Figs. 6.2-6.10)."""
import numpy as np
import pytest
import control

from cfs_support import synthesis as syn
from cfs_support.synthesis import (
    DeltaBlock, additive_weight, delay_model, disturbance_weight, synthesis_setup,
)

from _plants import flex_plant


@pytest.fixture(scope="module")
def setup3():
    return synthesis_setup(flex_plant(), disturbance_gain=10.0, delay=1.5 / 200)



# --------------------------------------------------------------------- weights
def test_additive_weight_eq_6_7_and_6_8():
    w = np.array([1.0, 50.0, 250.0, 1e4])
    W = additive_weight(0.06)
    Wt = additive_weight(0.06, split=False)
    expect = np.sqrt(0.06) * np.abs(1j * w + 50) / np.abs(1j * w + 250)
    assert np.allclose(np.abs(W(1j * w)).ravel(), expect, rtol=1e-12)
    assert np.allclose(np.abs(Wt(1j * w)).ravel(), expect ** 2, rtol=1e-12)
    # low-frequency level 0.06*(50/250)^2, high-frequency level 0.06 (Fig. 6.6)
    assert np.isclose(abs(Wt(0j)[0, 0] if np.ndim(Wt(0j)) else Wt(0j)), 0.06 * 0.04, rtol=1e-12)


def test_disturbance_weight_integrations():
    for k in (0, 1, 2):
        W = disturbance_weight(k, gain=3.0, corner=0.5)
        wv = np.array([10.0, 100.0])
        mag = np.abs(W(1j * wv)).ravel()
        assert np.allclose(mag, 3.0 / np.abs(1j * wv + 0.5) ** k)
    with pytest.raises(ValueError, match="n_integrators"):
        disturbance_weight(3)
    with pytest.raises(ValueError, match="corner"):
        disturbance_weight(1, corner=0.0)


def test_delay_model_is_allpass_pade():
    P = delay_model(1.5 / 200, 2)
    w = np.logspace(0, 3, 5)
    assert np.allclose(np.abs(P(1j * w)).ravel(), 1.0)
    num, den = control.pade(1.5 / 200, 2)
    assert np.allclose(P(1j * w).ravel(), control.tf(num, den)(1j * w).ravel())
    with pytest.raises(ValueError, match="delay"):
        delay_model(-1.0)


# --------------------------------------------------------------------- setup
def test_setup_block_sizes_add_up(setup3):
    S = setup3
    assert sum(b.n_out for b in S.blocks) == S.P.ninputs - S.ncon
    assert sum(b.n_in for b in S.blocks) == S.P.noutputs - S.nmeas
    assert [b.name for b in S.blocks] == ["additive", "multiplicative", "performance"]
    assert [b.mussv for b in S.blocks] == [[3, 3], [3, 3], [6, 6]]
    # block slices tile w and z in order
    sl = S.block_slices()
    assert sl[0] == (S.output_groups["z_add"], S.input_groups["w_add"])
    assert sl[-1][0] == slice(S.output_groups["e"].start, S.output_groups["z_u"].stop)
    assert len(S.input_names) == S.P.ninputs and len(S.output_names) == S.P.noutputs
    # states: plant 6 + Pade 2x3 + additive weights 3 in + 3 out
    assert S.P.nstates == 6 + 6 + 6


def test_setup_channels_have_the_thesis_meaning(setup3):
    """Check individual channels of P against the pieces (Fig. 6.9 wiring)."""
    S, G = setup3, flex_plant()
    w = np.array([0.7, 3.0, 40.0])
    H = np.moveaxis(S.P(1j * w), -1, 0)
    ig, og = S.input_groups, S.output_groups
    Gf = np.moveaxis(G(1j * w), -1, 0)
    Wa = additive_weight(0.06)(1j * w).ravel()
    Wd = disturbance_weight(0, 10.0)(1j * w).ravel()
    pade = delay_model(1.5 / 200)(1j * w).ravel()
    # z_u = 0.1 u ; z_add = Wa u
    assert np.allclose(H[:, og["z_u"], ig["u"]], 0.1 * np.eye(3))
    assert np.allclose(H[:, og["z_add"], ig["u"]], Wa[:, None, None] * np.eye(3))
    # y from u: G * pade (nominal P22), y from n: 0.01 I
    assert np.allclose(H[:, og["y"], ig["u"]], Gf * pade[:, None, None])
    assert np.allclose(H[:, og["y"], ig["n"]], 0.01 * np.eye(3))
    # e from d: G * Wd ; e from w_add: Wa ; z_mult from d: sqrt(.06) G Wd
    assert np.allclose(H[:, og["e"], ig["d"]], Gf * Wd[:, None, None])
    assert np.allclose(H[:, og["e"], ig["w_add"]], Wa[:, None, None] * np.eye(3))
    assert np.allclose(H[:, og["z_mult"], ig["d"]], np.sqrt(0.06) * Gf * Wd[:, None, None])
    assert np.allclose(H[:, og["e"], ig["w_mult"]], np.sqrt(0.06) * np.eye(3))


def test_band_emphasis_weight_shape():
    Wb = syn.band_emphasis_weight(14.0, 5.0, 0.3)
    mag = lambda w: float(np.abs(np.squeeze(Wb(1j * w))))   # noqa: E731
    assert mag(14.0) == pytest.approx(5.0, rel=1e-12)
    assert mag(1e-3) == pytest.approx(1.0, rel=1e-6) and mag(1e5) == pytest.approx(1.0, rel=1e-6)
    # the bump's relative half-width is of the order of `width`: at +-40 % it is below half its peak
    assert mag(14.0 * 1.4) < 0.5 * 5.0 and mag(14.0 / 1.4) < 0.5 * 5.0
    assert mag(14.0 * 1.05) > 0.8 * 5.0
    for bad in (dict(center=0.0, gain=2.0), dict(center=10.0, gain=0.5), dict(center=10.0, gain=2.0, width=3.0)):
        with pytest.raises(ValueError, match="band_emphasis_weight"):
            syn.band_emphasis_weight(**bad)


def test_performance_weight_shapes_only_the_performance_channels(setup3):
    """With a shaped performance weight, every e-row of P is the constant-weight e-row
    times W(jw); every other channel is unchanged."""
    Wb = syn.band_emphasis_weight(6.0, 4.0, 0.4)
    S = synthesis_setup(flex_plant(), disturbance_gain=10.0, delay=1.5 / 200, performance_weight=Wb)
    w = np.array([0.7, 6.0, 40.0])
    H = np.moveaxis(S.P(1j * w), -1, 0)
    H0 = np.moveaxis(setup3.P(1j * w), -1, 0)
    og = S.output_groups
    assert S.P.nstates == setup3.P.nstates + 3 * Wb.nstates
    wv = np.squeeze(Wb(1j * w))
    assert np.allclose(H[:, og["e"], :], wv[:, None, None] * H0[:, og["e"], :])
    others = [k for k in range(S.P.noutputs) if k not in range(og["e"].start, og["e"].stop)]
    assert np.allclose(H[:, others, :], H0[:, others, :])
    with pytest.raises(ValueError, match="SISO"):
        synthesis_setup(flex_plant(), performance_weight=control.append(Wb, Wb))
    with pytest.raises(ValueError, match="stable"):
        synthesis_setup(flex_plant(), performance_weight=control.tf([1.0], [1.0, -1.0]))


def test_setup_structural_block_and_other_disturbance_input():
    G0 = flex_plant()
    # extra plant input 3 (force on mass 2) and output 3 (its displacement) as
    # the structural channels; disturbance on input 0, control on 1..2.
    B = np.hstack([G0.B, G0.B[:, [2]]])
    C = np.vstack([G0.C, G0.C[[2]]])
    D = np.zeros((4, 4))
    G = control.StateSpace(G0.A, B, C, D)
    S = synthesis_setup(G, control_inputs=[1, 2], disturbance_inputs=[0],
                        structural={"inputs": [3], "outputs": [3]}, delay=None)
    names = [b.name for b in S.blocks]
    assert names == ["additive", "multiplicative", "structural", "performance"]
    st = S.blocks[2]
    assert (st.n_in, st.n_out, st.kind) == (1, 1, "repeated_real")
    assert S.blocks[0].n_in == 2 and S.blocks[0].n_out == 3
    assert sum(b.n_out for b in S.blocks) == S.n_w
    assert sum(b.n_in for b in S.blocks) == S.n_z
    assert S.ncon == 2 and S.nmeas == 3
    # structural output channel = plant output 3 driven by disturbance weight
    wv = np.array([2.0])
    H = S.P(1j * wv)[..., 0]
    Gf = G(1j * wv)[..., 0]
    assert np.allclose(H[S.output_groups["z_struct"], S.input_groups["d"]], Gf[3, 0])
    assert np.allclose(H[S.output_groups["e"], S.input_groups["w_struct"]], Gf[:3, [3]])
    with pytest.raises(ValueError, match="structural"):
        synthesis_setup(G, control_inputs=[3], structural={"inputs": [3], "outputs": [3]})


def test_setup_bad_inputs():
    with pytest.raises(TypeError, match="StateSpace"):
        synthesis_setup(np.eye(2))
    with pytest.raises(ValueError, match="out of range"):
        synthesis_setup(flex_plant(), control_inputs=[0, 7])
    with pytest.raises(ValueError, match="noise"):
        synthesis_setup(flex_plant(), noise=0.0)
    with pytest.raises(ValueError, match="kind"):
        DeltaBlock("x", 2, 2, kind="diagonal")



def test_sensing_comparison_fig_6_2():
    Ga, Gd = syn.sensing_comparison_example()
    w = np.array([100.0, 1000.0])
    # acceleration stays flat at high frequency, displacement rolls off 40 dB/dec
    ma, md = np.abs(Ga(1j * w)).ravel(), np.abs(Gd(1j * w)).ravel()
    assert np.isclose(ma[1] / ma[0], 1.0, rtol=0.05)
    assert np.isclose(md[1] / md[0], 0.01, rtol=0.05)
    assert np.allclose(Ga(1j * w).ravel(), -(w ** 2) * Gd(1j * w).ravel())


def test_input_multiplicative_block_for_proof_masses():
    G = flex_plant()
    S = synthesis_setup(G, input_multiplicative=0.2, delay=None)
    assert [b.name for b in S.blocks] == ["additive", "multiplicative", "input_multiplicative",
                                          "performance"]
    assert S.mu_spec() == [(3, 3), (3, 3), (3, 3), (6, 6)]
    wv = np.array([1.5])
    H = S.P(1j * wv)[..., 0]
    ig, og = S.input_groups, S.output_groups
    Gf = G(1j * wv)[..., 0]
    assert np.allclose(H[og["z_imult"], ig["u"]], np.sqrt(0.2) * np.eye(3))
    assert np.allclose(H[og["e"], ig["w_imult"]], np.sqrt(0.2) * Gf)
    assert sum(b.n_out for b in S.blocks) == S.n_w and sum(b.n_in for b in S.blocks) == S.n_z
