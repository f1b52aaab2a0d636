"""Tests of cfs_support.docking_simulation (thesis 7.3.2: the docking under control).

References are independent of the module: implementation.closed_loop_discrete
+ control.forced_response for each phase, generalised-momentum conservation
of the plastic impact, and the side-by-side M, D, K model of the free
structures (assembly.join_mdk, assembly.mdk_statespace).
"""
import numpy as np
import pytest
import control

from cfs_support import docking as dk
from cfs_support import docking_simulation as ds
from cfs_support.assembly import join_mdk, mdk_statespace
from cfs_support.implementation import closed_loop_discrete, discretize
from cfs_support.lft import frd

from _plants import ACC, D1, D2, K1, K2, M1, M2, W, docking_plants as _plants, rel as _rel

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
    T = ds.mdk_switch_map(L, Mf)
    Kd = _controller()
    rng = np.random.default_rng(0)
    N = 1200
    d = rng.normal(size=(N + 1, 1))
    x0 = np.zeros(10)
    x0[5 + 4] = 0.3                                   # structure II drifting: impact at docking
    sim = ds.docking_simulation(free, docked, Kd, FS, t0=2.0, t_end=N / FS, disturbance=d,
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
    xs_end = None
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
    sim0 = ds.docking_simulation(free, docked, Kd, FS, t0=N / FS, t_end=N / FS, disturbance=d,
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
    sim = ds.docking_simulation(free, docked, Kd, FS, t0=1.0, t_end=3.0,
                                disturbance=lambda t: np.sin(3 * t)[:, None],
                                disturbance_inputs=[1], control_inputs=[0], measured_outputs=[0])
    assert np.array_equal(sim.x_docked[0], sim.x_free[-1])
    # structure II at rest and undriven before the docking
    assert np.all(sim.x_free[:, P.nstates:] == 0.0)
    assert np.any(sim.x_docked[-1, P.nstates:] != 0.0)


def test_docking_simulation_bad_input():
    free, docked, L, Mf, Mj = _mdk_pair()
    T = ds.mdk_switch_map(L, Mf)
    Kd = _controller()
    kw = dict(t0=0.5, t_end=1.0, control_inputs=[0], measured_outputs=[0], switch_map=T)
    with pytest.raises(ValueError, match=r"controller is 1x1 .* needs 1x2"):
        ds.docking_simulation(free, docked, Kd, FS, **{**kw, "measured_outputs": [0, 1]})
    slow = discretize(control.ss(control.tf([-2.0], [1.0, 0.3])), 0.5)
    with pytest.raises(ValueError, match="below twice the highest modelled mode"):
        ds.docking_simulation(free, docked, slow, 0.5, **{**kw, "t_end": 10.0})
    with pytest.warns(RuntimeWarning, match="below twice the highest modelled mode"):
        ds.docking_simulation(free, docked, slow, 0.5, alias_check="warn", **{**kw, "t_end": 10.0})
    with pytest.raises(ValueError, match="alias_check"):
        ds.docking_simulation(free, docked, Kd, FS, alias_check="no", **kw)
    with pytest.raises(ValueError, match="does not match fs"):
        ds.docking_simulation(free, docked, Kd, 100.0, **kw)
    with pytest.raises(ValueError, match="switch_map has"):
        ds.docking_simulation(free, docked, Kd, FS, **{**kw, "switch_map": T[:, :-1]})
    with pytest.raises(ValueError, match="give switch_map"):
        ds.docking_simulation(free, docked, Kd, FS, **{**kw, "switch_map": None})
    with pytest.raises(ValueError, match="same channels"):
        ds.docking_simulation(free, docked[:3, :], Kd, FS, **kw)
    with pytest.raises(ValueError, match=r"t0=2\.0 must lie"):
        ds.docking_simulation(free, docked, Kd, FS, **{**kw, "t0": 2.0})
    with pytest.raises(ValueError, match="disturbance must have shape"):
        ds.docking_simulation(free, docked, Kd, FS, disturbance=np.zeros((5, 1)), **kw)
    with pytest.raises(ValueError, match="continuous-time"):
        ds.docking_simulation(control.sample_system(free, 0.005), docked, Kd, FS, **kw)
    with pytest.raises(ValueError, match="discrete-time controller"):
        ds.docking_simulation(free, docked, control.ss(control.tf([1.0], [1.0, 1.0])), FS, **kw)
    with pytest.raises(ValueError, match="not positive definite"):
        ds.mdk_switch_map(L, -Mf)
    with pytest.raises(ValueError, match="full column rank"):
        ds.mdk_switch_map(np.ones((5, 2)))


def test_append_secondary_matches_mdk_free_plant():
    """append_secondary(P, II) has the transfer functions of the side-by-side M, D, K model."""
    free, _, _, _, _ = _mdk_pair()
    P = mdk_statespace(M1, D1, K1, force_map=np.eye(3)[:, [0, 1]], outputs=ACC)
    S = mdk_statespace(M2, D2, K2, force_map=np.eye(2)[:, [0]], sensor_map=np.eye(2)[[1]],
                       outputs=ACC)
    G = ds.append_secondary(P, S)
    assert (G.ninputs, G.noutputs, G.nstates) == (2, 4, 10)
    assert _rel(frd(G, W), frd(free, W)) < 1e-12
    assert np.count_nonzero(frd(G, W)[:, 3]) == 0                  # II undriven


def test_assemble_state_map():
    free, docked, L, Mf, Mj = _mdk_pair()
    T = ds.mdk_switch_map(L, Mf)
    # free plant with two extra (actuator) states at the end, mapped one to one
    B = ds.assemble_state_map(10, 12, [(range(8), range(10), T), ([8, 9], [10, 11], "identity")])
    assert np.array_equal(B[:8, :10], T) and np.array_equal(B[8:, 10:], np.eye(2))
    assert np.count_nonzero(B[:8, 10:]) == 0 and np.count_nonzero(B[8:, :10]) == 0
    # if the free state satisfies the constraint, the map reproduces it exactly
    r = np.array([0.1, -0.2, 0.3, 0.05])
    v = np.array([1.0, 0.5, -0.7, 0.2])
    x = np.concatenate([L @ r, L @ v])
    assert np.allclose(T @ x, np.concatenate([r, v]), atol=1e-14)
    with pytest.raises(ValueError, match=r"pieces\[0\]: rows out of range"):
        ds.assemble_state_map(2, 2, [([5], [0], [[1.0]])])
    with pytest.raises(ValueError, match="has 1 columns, expected 2"):
        ds.assemble_state_map(2, 2, [([0], [0, 1], [[1.0]])])
