"""Tests of cfs_support.docking (thesis 7.3.1, Figs. 7.7-7.9, Chapter 7 evaluation).

References are independent of the module: a direct M, D, K join of two
spring-damper-mass chains (assembly.join_mdk), assembly.connect_lft, the
lower LFT F_l(P, -K^-1 delta_hat) evaluated on a frequency grid with an
explicit numerical inverse of K, the added-mass plant for a rigid secondary
structure, closed-form second-order peaks, and
implementation.closed_loop_discrete + control.forced_response for the
time-domain docking.
"""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
import control

from cfs_support import docking as dk
from cfs_support.assembly import Port, chain_mdk, connect_lft, join_mdk, mdk_statespace
from cfs_support.implementation import closed_loop_discrete, discretize
from cfs_support.lft import frd, lft_lower, static_system, feedback_static
from cfs_support.synthesis import synthesis_setup

W = np.logspace(-1, 1.5, 150)

# structure I: grounded chain; structure II: free-free chain (rigid-body mode)
M1, D1, K1 = chain_mdk([1.0, 2.0, 1.5], [0.02, 0.03, 0.01], [1.0, 3.0, 2.0])
M2, D2, K2 = chain_mdk([0.5, 0.3], [0.0, 0.01], [0.0, 2.0])
ACC = ("acceleration",)


def _rel(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


def _plants(port1=(2,), port2=(0,)):
    """P (force at every mass -> acceleration), K11 at port2, docked reference."""
    P = mdk_statespace(M1, D1, K1, outputs=ACC)
    E2 = np.eye(2)[:, list(port2)]
    K = mdk_statespace(M2, D2, K2, force_map=E2, sensor_map=E2.T, outputs=ACC)
    Mj, Dj, Kj, L2 = join_mdk(M1, D1, K1, M2, D2, K2, list(port1), list(port2))
    rest = [i for i in range(3) if i not in port1]
    S = np.eye(Mj.shape[0])[:, rest]
    Pd = mdk_statespace(Mj, Dj, Kj, force_map=S, sensor_map=S.T, outputs=ACC)
    return P, K, Pd, rest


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
    Hp, Hk = frd(P, W), frd(K, W)
    with pytest.raises(ValueError, match=r"K \+ P22/2 is singular at frequency index"):
        dk.docking_uncertainty(Hp, -0.5 * Hp[:, 2:, 2:])
    with pytest.raises(TypeError, match="FRD"):
        dk.docking_uncertainty(Hp, K)
    with pytest.raises(ValueError, match="number of docking channels"):
        dk.docking_extremes(frd(P, W))


# ---------------------------------------------------------------------------
# evaluation helpers
# ---------------------------------------------------------------------------
def _second_order(w0, zeta):
    return control.ss(control.tf([1.0], [1.0, 2 * zeta * w0, w0 ** 2]))


def test_peak_reduction_known_ratio():
    w = np.linspace(3.0, 25.0, 60001)
    op = frd(control.parallel(_second_order(5.0, 0.01), _second_order(20.0, 0.02)), w)
    cl = frd(control.parallel(_second_order(5.0, 0.1), _second_order(20.0, 0.02)), w)
    r = dk.peak_reduction(w, op[:, 0, 0], cl[:, 0, 0], [5.0, 20.0], halfwidth=0.1)
    exact = 0.1 * np.sqrt(1 - 0.1 ** 2) / (0.01 * np.sqrt(1 - 0.01 ** 2))
    assert r.ratio[0] == pytest.approx(exact, rel=2e-3)    # ~9.95:1 (other mode's tail)
    assert r.ratio[1] == pytest.approx(1.0, rel=2e-2)
    assert r.open_peak_freq[0] == pytest.approx(5.0 * np.sqrt(1 - 2 * 0.01 ** 2), abs=1e-3)
    assert not r.meets(10.0) and r.meets(0.9)
    # energy moved off the peak: closed/open > 1 away from resonance (at the
    # antiresonance of the sum of the two modes the open loop is small)
    ratio_grid = np.abs(cl[:, 0, 0]) / np.abs(op[:, 0, 0])
    assert r.max_amplification == pytest.approx(ratio_grid.max(), rel=1e-12)
    assert r.max_amplification > 1
    # isolated mode: exact to grid resolution
    w1 = np.linspace(4.0, 6.0, 20001)
    r1 = dk.peak_reduction(w1, frd(_second_order(5, 0.01), w1), frd(_second_order(5, 0.1), w1), [5])
    assert r1.ratio[0] == pytest.approx(exact, rel=1e-5)
    assert r1.ratio_db[0] == pytest.approx(20 * np.log10(exact), rel=1e-5)
    # MIMO rms sum: two identical channels give the same ratio
    op2 = np.concatenate([op, 2 * op], axis=1)
    cl2 = np.concatenate([cl, 2 * cl], axis=1)
    r2 = dk.peak_reduction(w, op2, cl2, [5.0], combine="rms")
    assert r2.ratio[0] == pytest.approx(r.ratio[0], rel=1e-12)
    assert r2.open_peak[0] == pytest.approx(np.sqrt(5) * r.open_peak[0], rel=1e-12)
    r3 = dk.peak_reduction(w, op2, cl2, [5.0], outputs=[1])
    assert r3.open_peak[0] == pytest.approx(2 * r.open_peak[0], rel=1e-12)


def test_peak_reduction_bad_input():
    w = np.linspace(1, 10, 50)
    H = np.ones(50)
    with pytest.raises(ValueError, match="no frequency of the grid"):
        dk.peak_reduction(w, H, H, [30.0])
    with pytest.raises(ValueError, match="frequencies but the frequency grid"):
        dk.peak_reduction(w, H[:40], H, [5.0])
    with pytest.raises(ValueError, match="strictly increasing"):
        dk.peak_reduction(w[::-1], H, H, [5.0])
    with pytest.raises(ValueError, match="halfwidth"):
        dk.peak_reduction(w, H, H, [5.0], halfwidth=1.5)
    with pytest.raises(ValueError, match="combine"):
        dk.peak_reduction(w, H, H, [5.0], combine="mean")
    with pytest.raises(ValueError, match="zero"):
        dk.peak_reduction(w, H, 0 * H, [5.0])


def test_nearest_axis_poles_continuous_and_discrete():
    s = np.array([-0.05 + 5j, -0.05 - 5j, -1 + 20j, -1 - 20j, -0.2 + 9j, -0.2 - 9j, -3.0])
    r = dk.nearest_axis_poles(s, n=2)
    assert np.allclose(r.poles, [-0.05 + 5j, -0.2 + 9j]) and r.stable
    assert np.allclose(r.damping, [0.05 / abs(s[0]), 0.2 / abs(s[4])])
    dt = 1 / 200
    z = np.exp(s * dt)
    rd = dk.nearest_axis_poles(z, n=3, dt=dt)
    assert np.allclose(rd.s, [-0.05 + 5j, -0.2 + 9j, -1 + 20j], atol=1e-9)
    assert np.allclose(rd.frequency, np.abs(rd.s))
    # from systems
    G = control.parallel(_second_order(5, 0.01), _second_order(12, 0.2))
    rs = dk.nearest_axis_poles(G, n=1)
    assert rs.frequency[0] == pytest.approx(5.0) and rs.damping[0] == pytest.approx(0.01)
    Gd = control.sample_system(G, dt, method="zoh")
    rz = dk.nearest_axis_poles(Gd, n=2)
    assert np.allclose(rz.frequency, [5.0, 12.0]) and np.allclose(rz.damping, [0.01, 0.2])
    unst = dk.nearest_axis_poles([0.1 + 3j, 0.1 - 3j, -1.0], n=1)
    assert not unst.stable and unst.damping[0] < 0
    with pytest.raises(ValueError, match="positive integer"):
        dk.nearest_axis_poles(s, n=0)


def test_least_damped_near():
    s = np.array([-0.05 + 5j, -0.05 - 5j, -0.3 + 11j, -0.3 - 11j, -0.02 + 11.8j, -0.02 - 11.8j, -1 + 20j, -1 - 20j])
    f, z = dk.least_damped_near(s, 11.5)
    assert f == pytest.approx(abs(s[4])) and z == pytest.approx(0.02 / abs(s[4]))
    dt = 1 / 200
    fd, zd = dk.least_damped_near(np.exp(s * dt), 11.5, dt=dt)
    assert fd == pytest.approx(f) and zd == pytest.approx(z)
    # an empty window falls back to the nearest pole
    f2, _ = dk.least_damped_near(s, 30.0, halfwidth=1.0)
    assert f2 == pytest.approx(abs(s[6]))
    G = control.parallel(_second_order(5, 0.01), _second_order(12, 0.2))
    assert dk.least_damped_near(G, 12.0) == pytest.approx((12.0, 0.2))
    with pytest.raises(ValueError, match="positive"):
        dk.least_damped_near(s, -1.0)


# ---------------------------------------------------------------------------
# docking simulation
# ---------------------------------------------------------------------------
FS = 200.0


def _mdk_pair():
    """Free (I and II side by side) and docked chains, same channels, + M-based map."""
    Mf = np.block([[M1, np.zeros((3, 2))], [np.zeros((2, 3)), M2]])
    Df = np.block([[D1, np.zeros((3, 2))], [np.zeros((2, 3)), D2]])
    Kf = np.block([[K1, np.zeros((3, 2))], [np.zeros((2, 3)), K2]])
    Mj, Dj, Kj, L2 = join_mdk(M1, D1, K1, M2, D2, K2, [2], [0])
    L = np.vstack([np.eye(3, 4), L2])                 # q_free = L r
    B0 = np.eye(5)[:, [0, 1]]                         # control at mass 0, disturbance at mass 1
    C0 = np.eye(5)[[0, 1, 2, 4]]                      # accelerations of I's masses and II's far mass
    free = mdk_statespace(Mf, Df, Kf, force_map=B0, sensor_map=C0, outputs=ACC)
    docked = mdk_statespace(Mj, Dj, Kj, force_map=L.T @ B0, sensor_map=C0 @ L, outputs=ACC)
    return free, docked, L, Mf, Mj


def _controller():
    # acceleration -> force, "integrated" velocity feedback on mass 0 (stable both ways)
    return discretize(control.ss(control.tf([-2.0], [1.0, 0.3])), FS)


def test_docking_simulation_equals_reference_and_maps_state():
    free, docked, L, Mf, Mj = _mdk_pair()
    T = dk.mdk_switch_map(L, Mf)
    Kd = _controller()
    rng = np.random.default_rng(0)
    N = 1200
    d = rng.normal(size=(N + 1, 1))
    x0 = np.zeros(10)
    x0[5 + 4] = 0.3                                   # structure II drifting: impact at docking
    sim = dk.docking_simulation(free, docked, Kd, FS, t0=2.0, t_end=N / FS, disturbance=d,
                                disturbance_inputs=[1], control_inputs=[0],
                                measured_outputs=[0], switch_map=T, x0=x0)
    k0 = sim.k_switch
    assert k0 == 400 and sim.t_switch == pytest.approx(2.0)
    assert sim.stable_free and sim.stable_docked
    # state at the switch: mapped, generalised momentum conserved (plastic impact)
    assert np.allclose(sim.x_docked[0], T @ sim.x_free[-1], rtol=0, atol=1e-14)
    vf, vd = sim.x_free[-1, 5:], sim.x_docked[0, 4:]
    assert np.allclose(L.T @ Mf @ vf, Mj @ vd, atol=1e-13)
    # reference: implementation.closed_loop_discrete + forced_response per phase
    t = sim.t
    ys = []
    X0 = np.concatenate([x0, np.zeros(Kd.nstates + 1)])
    for G, ks, X in ((free, np.arange(0, k0 + 1), X0), (docked, np.arange(k0, N + 1), None)):
        cl = closed_loop_discrete(G, Kd, control_inputs=[0], measured_outputs=[0],
                                  disturbance_inputs=[1], performance_outputs=None).sys
        if X is None:
            X = np.concatenate([T @ xs_end[:10], xs_end[10:]])
        r = control.forced_response(cl, T=t[ks] - t[ks[0]], U=d[ks, 0], X0=X,
                                    return_x=True)
        ys.append(np.atleast_2d(r.outputs).T)
        xs_end = np.asarray(r.states)[:, -1]
    ref = np.vstack([ys[0][:-1], ys[1]])
    assert _rel(sim.y, ref) < 1e-9
    # the controls are the delayed controller outputs; states of the controller recorded
    assert sim.u.shape == (N + 1, 1) and sim.x_controller.shape == (N + 1, Kd.nstates)
    assert sim.u[0, 0] == 0.0
    before, after = sim.rms(None, sim.t_switch), sim.rms(sim.t_switch)
    assert np.allclose(before, np.sqrt(np.mean(sim.y[:k0 + 1] ** 2, axis=0)))
    assert np.allclose(after, np.sqrt(np.mean(sim.y[k0:] ** 2, axis=0)))
    assert sim.rms(channels=[3]).shape == (1,)
    with pytest.raises(ValueError, match="no sample"):
        sim.rms(100.0, 101.0)
    # no switch at all (t0 = t_end) equals the free closed loop throughout
    sim0 = dk.docking_simulation(free, docked, Kd, FS, t0=N / FS, t_end=N / FS, disturbance=d,
                                 disturbance_inputs=[1], control_inputs=[0],
                                 measured_outputs=[0], switch_map=T, x0=x0)
    assert _rel(sim0.y[:k0], sim.y[:k0]) < 1e-14 and sim0.k_switch == N


def test_lft_docking_pair_simulation_identity_map():
    P, K, Pd, rest = _plants()
    free, docked, T = dk.lft_docking_pair(P, K)
    assert _rel(frd(free, W), frd(P, W)[:, rest][:, :, rest]) < 1e-12
    assert _rel(frd(docked, W), frd(Pd, W)) < 1e-10
    assert np.array_equal(T, np.eye(P.nstates + K.nstates))
    Kd = discretize(control.ss(control.tf([-1.0], [1.0, 0.5])), FS)
    sim = dk.docking_simulation(free, docked, Kd, FS, t0=1.0, t_end=3.0,
                                disturbance=lambda t: np.sin(3 * t)[:, None],
                                disturbance_inputs=[1], control_inputs=[0], measured_outputs=[0])
    assert np.array_equal(sim.x_docked[0], sim.x_free[-1])
    # structure II at rest and undriven before the docking
    assert np.all(sim.x_free[:, P.nstates:] == 0.0)
    assert np.any(sim.x_docked[-1, P.nstates:] != 0.0)


def test_docking_simulation_bad_input():
    free, docked, L, Mf, Mj = _mdk_pair()
    T = dk.mdk_switch_map(L, Mf)
    Kd = _controller()
    kw = dict(t0=0.5, t_end=1.0, control_inputs=[0], measured_outputs=[0], switch_map=T)
    with pytest.raises(ValueError, match=r"controller is 1x1 .* needs 1x2"):
        dk.docking_simulation(free, docked, Kd, FS, **{**kw, "measured_outputs": [0, 1]})
    slow = discretize(control.ss(control.tf([-2.0], [1.0, 0.3])), 0.5)
    with pytest.raises(ValueError, match="below twice the highest modelled mode"):
        dk.docking_simulation(free, docked, slow, 0.5, **{**kw, "t_end": 10.0})
    with pytest.warns(RuntimeWarning, match="below twice the highest modelled mode"):
        dk.docking_simulation(free, docked, slow, 0.5, alias_check="warn", **{**kw, "t_end": 10.0})
    with pytest.raises(ValueError, match="alias_check"):
        dk.docking_simulation(free, docked, Kd, FS, alias_check="no", **kw)
    with pytest.raises(ValueError, match="does not match fs"):
        dk.docking_simulation(free, docked, Kd, 100.0, **kw)
    with pytest.raises(ValueError, match="switch_map has"):
        dk.docking_simulation(free, docked, Kd, FS, **{**kw, "switch_map": T[:, :-1]})
    with pytest.raises(ValueError, match="give switch_map"):
        dk.docking_simulation(free, docked, Kd, FS, **{**kw, "switch_map": None})
    with pytest.raises(ValueError, match="same channels"):
        dk.docking_simulation(free, docked[:3, :], Kd, FS, **kw)
    with pytest.raises(ValueError, match=r"t0=2\.0 must lie"):
        dk.docking_simulation(free, docked, Kd, FS, **{**kw, "t0": 2.0})
    with pytest.raises(ValueError, match="disturbance must have shape"):
        dk.docking_simulation(free, docked, Kd, FS, disturbance=np.zeros((5, 1)), **kw)
    with pytest.raises(ValueError, match="continuous-time"):
        dk.docking_simulation(control.sample_system(free, 0.005), docked, Kd, FS, **kw)
    with pytest.raises(ValueError, match="discrete-time controller"):
        dk.docking_simulation(free, docked, control.ss(control.tf([1.0], [1.0, 1.0])), FS, **kw)
    with pytest.raises(ValueError, match="not positive definite"):
        dk.mdk_switch_map(L, -Mf)
    with pytest.raises(ValueError, match="full column rank"):
        dk.mdk_switch_map(np.ones((5, 2)))


def test_append_secondary_matches_mdk_free_plant():
    """append_secondary(P, II) has the transfer functions of the side-by-side M, D, K model."""
    free, _, _, _, _ = _mdk_pair()
    P = mdk_statespace(M1, D1, K1, force_map=np.eye(3)[:, [0, 1]], outputs=ACC)
    S = mdk_statespace(M2, D2, K2, force_map=np.eye(2)[:, [0]], sensor_map=np.eye(2)[[1]],
                       outputs=ACC)
    G = dk.append_secondary(P, S)
    assert (G.ninputs, G.noutputs, G.nstates) == (2, 4, 10)
    assert _rel(frd(G, W), frd(free, W)) < 1e-12
    assert np.count_nonzero(frd(G, W)[:, 3]) == 0                  # II undriven


def test_assemble_state_map():
    free, docked, L, Mf, Mj = _mdk_pair()
    T = dk.mdk_switch_map(L, Mf)
    # free plant with two extra (actuator) states at the end, mapped one to one
    B = dk.assemble_state_map(10, 12, [(range(8), range(10), T), ([8, 9], [10, 11], "identity")])
    assert np.array_equal(B[:8, :10], T) and np.array_equal(B[8:, 10:], np.eye(2))
    assert np.count_nonzero(B[:8, 10:]) == 0 and np.count_nonzero(B[8:, :10]) == 0
    # if the free state satisfies the constraint, the map reproduces it exactly
    r = np.array([0.1, -0.2, 0.3, 0.05])
    v = np.array([1.0, 0.5, -0.7, 0.2])
    x = np.concatenate([L @ r, L @ v])
    assert np.allclose(T @ x, np.concatenate([r, v]), atol=1e-14)
    with pytest.raises(ValueError, match=r"pieces\[0\]: rows out of range"):
        dk.assemble_state_map(2, 2, [([5], [0], [[1.0]])])
    with pytest.raises(ValueError, match="has 1 columns, expected 2"):
        dk.assemble_state_map(2, 2, [([0], [0, 1], [[1.0]])])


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
