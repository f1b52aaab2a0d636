"""Tests of cfs_support.docking (thesis 7.3.1, Figs. 7.7-7.9).

References are independent of the module: a direct M, D, K join of two
spring-damper-mass chains (assembly.join_mdk), assembly.connect_lft, the
lower LFT F_l(P, -K^-1 delta_hat) evaluated on a frequency grid with an
explicit numerical inverse of K, and the added-mass plant for a rigid
secondary structure.
"""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from cfs_support import docking as dk
from cfs_support.assembly import Port, chain_mdk, connect_lft, join_mdk, mdk_statespace
from cfs_support.lft import frd, lft_lower, static_system, feedback_static
from cfs_support.synthesis import synthesis_setup

from _plants import ACC, D1, D2, K1, K2, M1, M2, W, docking_plants as _plants, rel as _rel


def test_extremes_reproduce_P11_and_connection():
    P, K, Pd, rest = _plants()
    Ph = dk.docking_uncertainty(P, K)                 # port = last channels
    assert Ph.nstates == P.nstates + K.nstates         # 7.3.1
    assert Ph.input_labels[-1] == "w_dock[0]" and Ph.output_labels[-1] == "z_dock[0]"
    ex = dk.docking_extremes(Ph)
    assert (ex.delta_original, ex.delta_docked) == (1.0, -1.0)
    P11 = frd(P, W)[:, rest][:, :, rest]
    assert _rel(frd(ex.original, W), P11) < 1e-12
    assert _rel(frd(ex.docked, W), frd(Pd, W)) < 1e-10
    cl = connect_lft(P, K, Port((2,), (2,)))
    assert _rel(frd(ex.docked, W), frd(cl, W)) < 1e-10
    # same realisation as connect_lft up to the sign of structure II's state
    S = np.diag([1.0] * P.nstates + [-1.0] * K.nstates)
    for a, b in ((ex.docked.A, S @ cl.A @ S), (ex.docked.B, S @ cl.B),
                 (ex.docked.C, cl.C @ S), (ex.docked.D, cl.D)):
        assert np.allclose(a, b, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("delta", [-1.0, -0.6, 0.0, 0.35, 0.9, 1.0])
def test_intermediate_delta_equals_independent_lft(delta):
    P, K, _, _ = _plants()
    Ph = dk.docking_uncertainty(P, K)
    got = dk.docked_family(Ph, [delta], omega=W)[0]
    dh = float(dk.delta_hat_from_delta(delta))
    Kinv = np.linalg.inv(frd(K, W))                   # independent: explicit K^-1
    ref = lft_lower(frd(P, W), -dh * Kinv)
    assert _rel(got, ref) < 1e-10


def test_nominal_plant_is_half_secondary_structure():
    """P_hat11 (delta = 0) = P docked with structure II of half M, D, K (7.3.1)."""
    P, K, _, rest = _plants()
    Ph = dk.docking_uncertainty(P, K)
    Mj, Dj, Kj, _ = join_mdk(M1, D1, K1, M2 / 2, D2 / 2, K2 / 2, [2], [0])
    S = np.eye(4)[:, rest]
    ref = mdk_statespace(Mj, Dj, Kj, force_map=S, sensor_map=S.T, outputs=ACC)
    assert _rel(frd(Ph, W)[:, :2, :2], frd(ref, W)) < 1e-10


def test_family_passes_through_added_mass_plants():
    """Rigid secondary mass m: F_l(P_hat, delta) = P with mass delta_hat*m added."""
    m = 0.953
    P, _, _, rest = _plants()
    Ph = dk.docking_uncertainty(P, static_system([[1.0 / m]]))
    deltas = np.array([-1.0, -0.2, 0.5])
    fam = dk.docked_family(Ph, deltas, omega=W)
    for d, H in zip(deltas, fam):
        Mm = M1.copy()
        Mm[2, 2] += float(dk.delta_hat_from_delta(d)) * m
        S = np.eye(3)[:, rest]
        ref = mdk_statespace(Mm, D1, K1, force_map=S, sensor_map=S.T, outputs=ACC)
        assert _rel(H, frd(ref, W)) < 1e-10


def test_two_direction_port_in_the_middle_and_mimo_K():
    """n = 2 directions, port not last, K11 picked from a larger K model."""
    P = mdk_statespace(M1, D1, K1, outputs=ACC)
    Kfull = mdk_statespace(M2, D2, K2, outputs=ACC)     # 2x2, port = both masses
    Mj, Dj, Kj, _ = join_mdk(M1, D1, K1, M2, D2, K2, [0, 1], [0, 1])
    S = np.eye(3)[:, [2]]
    Pd = mdk_statespace(Mj, Dj, Kj, force_map=S, sensor_map=S.T, outputs=ACC)
    Ph = dk.docking_uncertainty(P, Kfull, p_port=Port((0, 1), (0, 1)))
    assert dk.structural_spec(Ph) == {"inputs": [1, 2], "outputs": [1, 2], "kind": "repeated_real"}
    ex = dk.docking_extremes(Ph)
    assert _rel(frd(ex.docked, W), frd(Pd, W)) < 1e-10
    assert _rel(frd(ex.original, W), frd(P, W)[:, 2:, 2:]) < 1e-12
    # K given as a larger model with k_port: the one-direction case
    P1, K1p, Pd1, _ = _plants(port2=(1,))
    Ph1 = dk.docking_uncertainty(P1, Kfull, k_port=Port((1,), (1,)))
    assert _rel(frd(dk.docking_extremes(Ph1).docked, W), frd(Pd1, W)) < 1e-10


def test_frd_version_matches_state_space():
    P, K, _, _ = _plants()
    Ph = dk.docking_uncertainty(P, K)
    Hf = dk.docking_uncertainty(frd(P, W), frd(K, W))
    assert _rel(Hf, frd(Ph, W)) < 1e-11
    fam = dk.docked_family(Hf, [-1.0, 1.0], n=1)
    assert _rel(fam[0], frd(dk.docking_extremes(Ph).docked, W)) < 1e-10


def test_printed_sign_conventions():
    """Printed Fig. 7.9 = delta -> -delta; printed Fig. 7.8's (1,2) sign is not a family."""
    P, K, Pd, rest = _plants()
    P11 = frd(P, W)[:, rest][:, :, rest]
    Ph9 = dk.docking_uncertainty(P, K, convention="fig7.9")
    Ph7 = dk.docking_uncertainty(P, K)
    assert np.allclose(Ph9.B[:, -1], -Ph7.B[:, -1]) and np.allclose(Ph9.D[:, -1], -Ph7.D[:, -1])
    ex9 = dk.docking_extremes(Ph9, convention="fig7.9")
    assert (ex9.delta_original, ex9.delta_docked) == (-1.0, 1.0)
    assert _rel(frd(lft_lower(Ph9, -np.eye(1)), W), P11) < 1e-12       # text: "delta=-1 original"
    assert _rel(frd(lft_lower(Ph9, np.eye(1)), W), frd(Pd, W)) < 1e-10
    # Fig. 7.8 as printed: only the (1,2) block negated
    H = dk.docking_uncertainty(frd(P, W), frd(K, W))
    H[:, :-1, -1:] *= -1
    bad = lft_lower(H, np.eye(1))
    assert _rel(bad, P11) > 0.1
    assert _rel(bad, 2 * H[:, :-1, :-1] - P11) < 1e-10


def test_synthesis_setup_structural_block_closes_to_docked_plant():
    P, K, Pd, rest = _plants()
    Ph = dk.docking_uncertainty(P, K)
    spec = dk.structural_spec(Ph)
    setup = synthesis_setup(Ph, control_inputs=[0], disturbance_inputs=[1],
                            measured_outputs=[0, 1], structural=spec, additive=None,
                            multiplicative=None, delay=None)
    blk = [b for b in setup.blocks if b.name == "structural"]
    assert len(blk) == 1 and (blk[0].n_in, blk[0].n_out, blk[0].kind) == (1, 1, "repeated_real")
    assert (1, 1, "real") in setup.mu_spec()
    zs, ws = setup.output_groups["z_struct"], setup.input_groups["w_struct"]
    iu, iy = setup.input_groups["u"], setup.output_groups["y"]
    for delta, ref in ((-1.0, frd(Pd, W)), (1.0, frd(P, W)[:, rest][:, :, rest])):
        G = feedback_static(setup.P, delta * np.eye(1), list(range(zs.start, zs.stop)),
                            list(range(ws.start, ws.stop)))
        Hyu = frd(G, W)[:, iy][:, :, iu]
        assert _rel(Hyu, ref[:, :, [0]]) < 1e-9


def test_bad_docking_models():
    P, K, _, _ = _plants()
    D22 = float(P.D[2, 2])                               # 1/m3
    with pytest.raises(ValueError, match=r"static term K\(inf\) \+ P22\(inf\)/2 = H \+ D22/2"):
        dk.docking_uncertainty(P, static_system([[-D22 / 2]]))
    with pytest.raises(ValueError, match=r"H \+ D22 = K\(inf\) \+ P22\(inf\) \(the docked end"):
        dk.docking_uncertainty(P, static_system([[-D22]]))
    with pytest.raises(ValueError, match=r"singular at delta_hat = 0\.8"):
        dk.docking_uncertainty(P, static_system([[-0.8 * D22]]))
    with pytest.raises(ValueError, match="undocked end"):
        Kd = mdk_statespace(M2, D2, K2, force_map=np.eye(2)[:, [0]],
                            sensor_map=np.eye(2)[[0]], outputs=("velocity",))
        dk.docking_uncertainty(P, Kd)
    with pytest.raises(ValueError, match="square attachment"):
        dk.docking_uncertainty(P, mdk_statespace(M2, D2, K2, force_map=np.eye(2)[:, [0]],
                                                 outputs=ACC))
    with pytest.raises(ValueError, match="directions"):
        dk.docking_uncertainty(P, K, p_port=Port((1, 2), (1, 2)))
    with pytest.raises(ValueError, match="convention"):
        dk.docking_uncertainty(P, K, convention="fig7.8")
    Hp = frd(P, W)
    with pytest.raises(ValueError, match=r"K \+ P22/2 is singular at frequency index"):
        dk.docking_uncertainty(Hp, -0.5 * Hp[:, 2:, 2:])
    with pytest.raises(TypeError, match="FRD"):
        dk.docking_uncertainty(Hp, K)
    with pytest.raises(ValueError, match="number of docking channels"):
        dk.docking_extremes(frd(P, W))


@settings(max_examples=15, deadline=None)
@given(st.lists(st.floats(0.3, 3.0), min_size=6, max_size=6), st.integers(0, 2),
       st.integers(0, 1), st.floats(-1.0, 1.0))
def test_random_chains_family_vs_direct_join(vals, j1, j2, delta):
    """Random chains and ports: delta=-1 is the direct join, any delta the LFT in delta_hat."""
    m1, k1 = vals[:3], vals[3:]
    Ma, Da, Ka = chain_mdk(m1, [0.02 * k for k in k1], k1)
    P = mdk_statespace(Ma, Da, Ka, outputs=ACC)
    E2 = np.eye(2)[:, [j2]]
    K = mdk_statespace(M2, D2, K2, force_map=E2, sensor_map=E2.T, outputs=ACC)
    Ph = dk.docking_uncertainty(P, K, p_port=Port((j1,), (j1,)))
    rest = [i for i in range(3) if i != j1]
    Mj, Dj, Kj, _ = join_mdk(Ma, Da, Ka, M2, D2, K2, [j1], [j2])
    S = np.eye(4)[:, rest]
    ref = frd(mdk_statespace(Mj, Dj, Kj, force_map=S, sensor_map=S.T, outputs=ACC), W)
    assert _rel(frd(dk.docking_extremes(Ph).docked, W), ref) < 1e-9
    dh = float(dk.delta_hat_from_delta(delta))
    Hp = frd(P, W)
    Hd = lft_lower(Hp[:, rest + [j1]][:, :, rest + [j1]], -dh * np.linalg.inv(frd(K, W)))
    assert _rel(dk.docked_family(Ph, [delta], omega=W)[0], Hd) < 1e-9
