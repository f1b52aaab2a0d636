"""Tests for cfs_support.truth.proofmass (nonlinear proof-mass actuators, thesis 3.4.2, 7.2.4, Figs. 7.5-7.6)."""
import numpy as np
import pytest
import scipy.linalg as sla
import control
from hypothesis import given, settings, strategies as st

from cfs_support.truth import proofmass as pm
from cfs_support import truth
from cfs_support.implementation import closed_loop_discrete, discretize

FS = 200.0


@pytest.fixture(scope="module")
def model_truth():
    """Friction-free part with the truth's approximation (no platform feedback)."""
    return pm.proof_mass_model(platform_feedback=False)


@pytest.fixture(scope="module")
def model():
    """The physical coupled model (default)."""
    return pm.proof_mass_model()


def _frd(sys, w):
    return np.moveaxis(np.asarray(sys(1j * w)).reshape(sys.noutputs, sys.ninputs, -1), -1, 0)


def _controller():
    """A small, stabilising colocated low-pass feedback (3x3, discrete at 200 Hz)."""
    K = control.append(*[control.ss(control.tf([-2e-3 * 10.0], [1.0, 10.0]))] * 3)
    return discretize(K, FS)


# ----------------------------------------------------------------------------
# linear limit = the truth
# ----------------------------------------------------------------------------
def _frd_error_bound(sys, w):
    """First-order bound on the rounding error of ``_frd(sys, w)`` at each frequency.

    python-control evaluates ``C (jwI - A)^-1 B + D`` by a Hessenberg reduction of
    ``A`` and a solve (slycot ``tb05ad``): norm-wise backward stable, i.e. the result
    is exact for some ``A + dA`` with ``||dA|| <= n eps ||A||``.  To first order the
    error is then at most ``n eps ||A|| ||C (jwI-A)^-1|| ||(jwI-A)^-1 B||`` (2-norms).
    This bound depends on the *realisation* (through ``||A||``), not only on the
    transfer function: a badly scaled realisation evaluates badly on every machine,
    by a different amount on every BLAS kernel.
    """
    A, B, C = (np.asarray(X) for X in (sys.A, sys.B, sys.C))
    n = A.shape[0]
    scale = n * np.finfo(float).eps * np.linalg.norm(A, 2)
    out = np.empty(w.size)
    for k, wk in enumerate(w):
        M = 1j * wk * np.eye(n) - A
        out[k] = scale * np.linalg.norm(np.linalg.solve(M.T, C.T).T, 2) * np.linalg.norm(np.linalg.solve(M, B), 2)
    return out


def _balanced(sys):
    """The same system after diagonal balancing of ``A`` (LAPACK gebal).

    The scaling factors are powers of 2, so the similarity is exact in floating
    point: the balanced realisation has *exactly* the computed transfer function,
    and its ``||A||`` (hence :func:`_frd_error_bound`) is as small as a diagonal
    scaling makes it.
    """
    A, B, C, D = (np.asarray(X, float) for X in (sys.A, sys.B, sys.C, sys.D))
    _, (sc, _) = sla.matrix_balance(A, permute=False, separate=True)
    return control.ss(A * (1.0 / sc)[:, None] * sc[None, :], B / sc[:, None], C * sc[None, :], D)


def test_frictionless_model_is_the_truth(model_truth):
    """With the truth's approximation (no platform feedback) and no friction the
    proof-mass model has the truth's transfer function, with and without the 3.4.3
    anti-alias filter.

    The two are different realisations (built through different mass-matrix
    inverses), so their FRFs agree to the rounding of their evaluations: at each
    frequency the difference must lie within the sum of the two first-order error
    bounds (:func:`_frd_error_bound`), evaluated on exactly balanced realisations
    (:func:`_balanced`).  A fixed tolerance on the raw realisations did not hold:
    with the filter, the truth's companion-form local loops (output row
    ``m_p (p1 p2)^2 ~ 4e6``) gave ``||A|| ~ 1e8``, a bound of 7e-2 of the peak,
    and actual errors of 7e-6 (Haswell), 4e-6 (Nehalem) and 3e-5 (Sandybridge,
    failing 1e-5).  The truth now puts the loops in physical coordinates when the
    filter is on, so even its raw realisation is as well conditioned as the
    model's; that is asserted too.
    """
    w = np.logspace(-1, 2.7, 400)
    for antialias in (False, True):
        s_model = model_truth.linear_system() if not antialias else \
            pm.proof_mass_model(platform_feedback=False, antialias=True).linear_system()
        s_truth_raw = truth.cfs_truth(antialias=antialias)
        s_model, s_truth = _balanced(s_model), _balanced(s_truth_raw)
        H, Ht = _frd(s_model, w), _frd(s_truth, w)
        diff = np.max(np.abs(H - Ht), axis=(1, 2))
        bound = _frd_error_bound(s_model, w) + _frd_error_bound(s_truth, w)
        worst = int(np.argmax(diff / bound))
        assert np.all(diff <= bound), (
            f"antialias={antialias}: FRFs differ by {diff[worst]:.3g} at {w[worst]:.3g} rad/s, "
            f"beyond the rounding bound {bound[worst]:.3g}")
        if antialias:
            # the filtered truth is as well conditioned as the model (within 10x)
            raw_model = pm.proof_mass_model(platform_feedback=False, antialias=True).linear_system()
            assert np.max(_frd_error_bound(s_truth_raw, w)) <= 10 * np.max(_frd_error_bound(raw_model, w))
            assert np.max(bound) <= 1e-5 * np.max(np.abs(Ht))   # the former fixed tolerance, now implied


def test_local_loop_gains_reproduce_G(model):
    p = truth.load_parameters()["proof_mass_loop"]
    assert model.m_p == p["moving_mass"]
    assert model.k_p == pytest.approx(p["moving_mass"] * p["p1"] * p["p2"])
    assert model.k_d == pytest.approx(p["moving_mass"] * (p["p1"] + p["p2"]))


def test_frictionless_time_response_matches_truth(model_truth):
    """Voice-coil-1 chirp plus a small sine on proof mass 2, compared with the ZOH truth."""
    n = 1200
    t = np.arange(n) / FS
    w = np.sin(2 * np.pi * 0.05 * t * t)                     # slow sweep on vc1
    cmd = np.zeros((n, 3))
    cmd[:, 1] = 1e-4 * np.sin(7.0 * t)
    sim = pm.simulate_proof_mass_loop(None, n / FS, w, 0.5, command=cmd, friction=None,
                                      bearing_noise=0.0, force_limit=None, model=model_truth)
    Gd = control.sample_system(truth.cfs_truth(), 1 / FS, method="zoh")
    u = np.zeros((6, n))
    u[0] = 0.5 * w
    u[4] = cmd[:, 1]
    y = control.forced_response(Gd, T=t, U=u).outputs.T
    assert np.max(np.abs(sim.acc - y)) <= 1e-9 * np.max(np.abs(y))
    # the local loop: s = G d exactly (ZOH), reaction = m_p s''
    assert sim.slow_periods == 0 and not sim.stuck.any()


def test_closed_loop_matches_implementation_closed_loop_discrete(model_truth):
    Kd = _controller()
    G = truth.cfs_truth()
    cl = closed_loop_discrete(G, Kd, control_inputs=[3, 4, 5], measured_outputs=[3, 4, 5],
                              disturbance_inputs=[0])
    assert cl.stable
    n = 1000
    t = np.arange(n) / FS
    w = np.where(t < 1.0, np.sin(2 * np.pi * 3 * t), 0.0)
    sim = pm.simulate_proof_mass_loop(Kd, n / FS, w, 2.0, friction=None, bearing_noise=0.0,
                                      force_limit=None, model=model_truth)
    y = control.forced_response(cl.sys, T=t, U=2.0 * w[None, :]).outputs.T
    assert np.max(np.abs(sim.acc - y)) <= 1e-8 * np.max(np.abs(y))
    assert np.max(np.abs(sim.controller_output)) > 0


def test_platform_feedback_is_a_small_physical_correction(model, model_truth):
    """The coupled model's modes stay within 0.5 % of the truth's; M is SPD."""
    lam = np.linalg.eigvals(model.A)
    lam_t = np.linalg.eigvals(model_truth.A)
    osc = np.sort(np.abs(lam[lam.imag > 1e-6]))[:9]
    osc_t = np.sort(np.abs(lam_t[lam_t.imag > 1e-6]))[:9]
    assert np.allclose(osc, truth.TABLE_3_3_FREQUENCIES, rtol=5e-3)
    assert np.allclose(osc_t, truth.TABLE_3_3_FREQUENCIES, rtol=1e-9)
    assert np.max(np.abs(osc / osc_t - 1)) > 1e-5           # it is a real correction
    assert np.allclose(model.M, model.M.T)
    assert np.min(np.linalg.eigvalsh(model.M)) > 0
    with pytest.raises(ValueError, match="platform_feedback=True"):
        model_truth.energy(np.zeros(model_truth.nstates))


# ----------------------------------------------------------------------------
# stiction
# ----------------------------------------------------------------------------
def test_small_command_sticks_large_command_tracks(model):
    fr = pm.BearingFriction()
    dead = fr.static / model.k_p                            # 0.27 mm
    df = pm.sine_describing_function([0.5 * dead, 2.0 * dead, 5 * dead, 40.0 * dead], 20.0,
                                     n_periods=12, model=model)
    N = np.abs(df["N"])
    assert N[0] < 1e-12 and df["stuck_fraction"][0] == 1.0  # stuck: no motion (to rounding)
    assert np.all(np.diff(N) > 0)                           # gain rises with amplitude
    assert N[-1] > 0.95 and abs(np.angle(df["N"][-1], deg=True)) < 10
    # and the stuck case by direct simulation: zero relative motion, zero force
    n = 800
    t = np.arange(n) / FS
    cmd = 0.9 * dead * np.sin(20 * t)
    sim = pm.simulate_proof_mass_loop(None, n / FS, command=cmd, bearing_noise=0.0, model=model)
    assert np.max(np.abs(sim.s_fine)) < 1e-12 * dead
    assert sim.stuck_fine.all()
    assert np.max(np.abs(sim.friction_fine[:, 0])) <= fr.static + 1e-12
    # without friction the same command moves the mass as G predicts
    sim0 = pm.simulate_proof_mass_loop(None, n / FS, command=cmd, friction=None,
                                       bearing_noise=0.0, model=model)
    assert np.max(np.abs(sim0.s_fine[:, 0])) > 0.5 * dead


def test_chirp_effective_gain_rises_with_amplitude(model):
    r = pm.effective_gain_vs_amplitude([1e-4, 1e-3, 1e-2], duration=10.24,
                                       bearing_noise=0.0, model=model, progress=False)
    g = r["magnitude"]
    assert g[0] < 0.02 and g[-1] > 0.9 and np.all(np.diff(g) > 0)
    assert np.all(np.diff(r["stuck_fraction"][:, 0]) < 0)
    assert np.all(np.abs(r["accelerometer_gain"]) <= 1.1)
    # the frictionless experiment is its own reference
    lin = pm.measure_proof_mass_frf(1e-3, duration=10.24, friction=None, bearing_noise=0.0,
                                    model=model)
    assert abs(lin.effective_gain - 1) < 1e-10
    assert np.allclose(lin.H, lin.H_ref)


def test_released_mass_stops_inside_the_stiction_deadband(model):
    fr = pm.BearingFriction()
    sim = pm.simulate_proof_mass_loop(None, 2.0, None, initial_offset=[5e-3, 0, 0],
                                      bearing_noise=0.0, force_limit=None, model=model)
    assert sim.stuck_fine[-1].all()
    assert abs(sim.s_fine[-1, 0]) <= fr.static / model.k_p * (1 + 1e-9)
    assert abs(sim.s_fine[-1, 0]) > 0                        # a residual offset remains


def test_energy_balance_and_friction_dissipates(model):
    """E(0) - E(T) = viscous + dry dissipation; dry friction never does positive work."""
    sim = pm.simulate_proof_mass_loop(None, 3.0, None, initial_offset=[6e-3, -4e-3, 2e-3],
                                      bearing_noise=0.0, force_limit=None, model=model,
                                      return_states=True)
    X = sim.x_fine
    E = model.energy(X)
    h = 1.0 / sim.fs_internal
    zd = X[:, 12:24]
    p_visc = np.einsum("ki,ij,kj->k", zd, model.D, zd)
    phi = sim.friction_fine - sim.friction.viscous * sim.v_fine     # dry part
    vm = 0.5 * (sim.v_fine[:-1] + sim.v_fine[1:])
    p_dry = np.sum(phi[:-1] * vm, axis=1)
    assert np.min(p_dry) >= -1e-9 * np.max(np.abs(p_dry))
    w_dry = np.sum(p_dry) * h
    w_visc = np.sum(0.5 * (p_visc[:-1] + p_visc[1:])) * h
    assert w_dry > 0.03 * (E[0] - E[-1])                      # friction takes a real share
    assert (E[0] - E[-1]) == pytest.approx(w_visc + w_dry, rel=0.02)
    assert np.all(np.diff(E) <= 1e-9 * E[0])                  # never gains energy
    assert np.all(sim.friction_work() >= 0)


def test_block_update_equals_step_by_step(model):
    Kd = _controller()
    n = 600
    kw = dict(disturbance="chirp", amplitude=3.0, command=np.c_[2e-3 * np.sin(9 * np.arange(n) / FS)],
              bearing_noise=0.05, sensor_noise=1e-4, rng=5, model=model)
    a = pm.simulate_proof_mass_loop(Kd, n / FS, **kw)
    b = pm.simulate_proof_mass_loop(Kd, n / FS, integrator="step", **kw)
    assert a.fast_periods > 0 and a.slow_periods > 0 and b.fast_periods == 0
    assert np.array_equal(a.stuck_fine, b.stuck_fine)
    assert np.max(np.abs(a.acc - b.acc)) <= 1e-6 * np.max(np.abs(b.acc))
    assert np.max(np.abs(a.s_fine - b.s_fine)) <= 1e-6 * np.max(np.abs(b.s_fine))


# ----------------------------------------------------------------------------
# bearing noise (Fig. 7.6)
# ----------------------------------------------------------------------------
def test_bearing_noise_raises_colocated_floor(model):
    """Noise in bearing 1 (mass rolling) shows on accelerometer 4 far above platform 2's."""
    n = 4096
    t = np.arange(n) / FS
    cmd = np.c_[5e-3 * np.sin(2 * np.pi * 1.0 * t)]
    kw = dict(command=cmd, sensor_noise=1e-4, rng=3, model=model)
    noisy = pm.simulate_proof_mass_loop(None, n / FS, bearing_noise=[0.05, 0, 0], **kw)
    clean = pm.simulate_proof_mass_loop(None, n / FS, bearing_noise=0.0, **kw)
    w, P = pm.noise_floor(noisy, start=2.0)
    _, P0 = pm.noise_floor(clean, start=2.0)
    band = (w > 40) & (w < 120)                   # above the 1 Hz drive and its harmonics' bulk
    rise = np.median(P[band], axis=0) / np.median(P0[band], axis=0)
    added = np.median(P[band] - P0[band], axis=0)         # noise-induced PSD
    print("floor rise", rise, "added PSD", added)
    assert rise[3] > 100 * rise[0]               # colocated acc4 vs distant acc1
    assert added[3] > 1e3 * np.max(added[:3])    # platform 2 barely sees it
    assert added[3] > 10 * max(added[4], added[5])  # nor do the other bottom-bay sensors
    assert rise[3] > 1000
    assert noisy.stuck_fraction[0] < 0.5 and noisy.stuck_fraction[1] == 1.0


def test_stuck_mass_absorbs_bearing_noise(model):
    sim = pm.simulate_proof_mass_loop(None, 2.0, None, bearing_noise=0.05, rng=1,
                                      sensor_noise=0.0, model=model)
    assert sim.stuck_fine.all()
    assert np.max(np.abs(sim.acc)) < 1e-12


def test_determinism_with_seed(model):
    kw = dict(disturbance="pseudo_random", amplitude=2.0, bearing_noise=0.05, sensor_noise=1e-3,
              model=model)
    a = pm.simulate_proof_mass_loop(None, 2.0, rng=11, **kw)
    b = pm.simulate_proof_mass_loop(None, 2.0, rng=np.random.default_rng(11), **kw)
    c = pm.simulate_proof_mass_loop(None, 2.0, rng=12, **kw)
    assert np.array_equal(a.acc, b.acc) and np.array_equal(a.s_fine, b.s_fine)
    assert not np.array_equal(a.acc, c.acc)


def test_large_gain_loop_diverges_cleanly(model):
    """An unstable closed loop is flagged (NaN tail), not an overflow."""
    K = discretize(control.append(*[control.ss(control.tf([5.0], [1.0]))] * 3), FS)
    sim = pm.simulate_proof_mass_loop(K, 10.0, "chirp", 1.0, bearing_noise=0.0, force_limit=None,
                                      friction=None, model=model)
    assert sim.diverged
    assert np.isnan(sim.acc[-1]).all()


# ----------------------------------------------------------------------------
# bad input
# ----------------------------------------------------------------------------
def test_bad_inputs(model):
    with pytest.raises(ValueError, match="non-negative"):
        pm.BearingFriction(static=-0.1)
    with pytest.raises(ValueError, match="must not exceed the static"):
        pm.BearingFriction(static=0.1, coulomb=0.2)
    with pytest.raises(ValueError, match="unknown friction parameter"):
        pm.simulate_proof_mass_loop(None, 1.0, friction={"stiction": 1.0}, model=model)
    with pytest.raises(ValueError, match="non-negative"):
        pm.simulate_proof_mass_loop(None, 1.0, friction={"coulomb": -1.0}, model=model)
    with pytest.raises(ValueError, match="loop damping"):
        pm.simulate_proof_mass_loop(None, 1.0, friction={"viscous": 100.0}, model=model)
    K2 = discretize(control.append(*[control.ss(control.tf([1.0], [1.0, 1.0]))] * 2), FS)
    with pytest.raises(ValueError, match=r"3x3 \(3 proof-mass commands"):
        pm.simulate_proof_mass_loop(K2, 1.0, model=model)
    with pytest.raises(ValueError, match="dt="):
        pm.simulate_proof_mass_loop(discretize(control.append(*[control.ss(control.tf([1.0], [1.0, 1.0]))] * 3), 100.0),
                                    1.0, model=model)
    with pytest.raises(ValueError, match="discrete-time"):
        pm.simulate_proof_mass_loop(control.append(*[control.ss(control.tf([1.0], [1.0, 1.0]))] * 3),
                                    1.0, model=model)
    with pytest.raises(TypeError, match="controller_d"):
        pm.simulate_proof_mass_loop(np.eye(3), 1.0, model=model)
    with pytest.raises(ValueError, match="whole number"):
        pm.simulate_proof_mass_loop(None, 1.0025, model=model)
    with pytest.raises(ValueError, match="bearing_noise"):
        pm.simulate_proof_mass_loop(None, 1.0, bearing_noise=-0.1, model=model)
    with pytest.raises(ValueError, match="bearing_noise"):
        pm.simulate_proof_mass_loop(None, 1.0, bearing_noise=[0.1, 0.1], model=model)
    with pytest.raises(ValueError, match="measured_outputs"):
        pm.simulate_proof_mass_loop(None, 1.0, measured_outputs=[3, 6], model=model)
    with pytest.raises(ValueError, match="disturbance must be 1-D or have 3 columns"):
        pm.simulate_proof_mass_loop(None, 1.0, np.zeros((200, 2)), model=model)
    with pytest.raises(ValueError, match="NaN"):
        pm.simulate_proof_mass_loop(None, 1.0, np.full(200, np.nan), model=model)
    with pytest.raises(ValueError, match="initial_offset"):
        pm.simulate_proof_mass_loop(None, 1.0, initial_offset=[1.0, 2.0], model=model)
    with pytest.raises(ValueError, match="integrator"):
        pm.simulate_proof_mass_loop(None, 1.0, integrator="rk4", model=model)
    with pytest.raises(ValueError, match="substeps"):
        pm.simulate_proof_mass_loop(None, 1.0, substeps=0, model=model)
    with pytest.raises(ValueError, match="amplitude must be a positive"):
        pm.measure_proof_mass_frf(0.0, model=model)
    with pytest.raises(ValueError, match="actuator"):
        pm.measure_proof_mass_frf(1e-3, actuator=3, model=model)
    with pytest.raises(ValueError, match="amplitudes"):
        pm.effective_gain_vs_amplitude([1e-3, -1e-3], model=model, progress=False)
    with pytest.raises(ValueError, match="omega"):
        pm.sine_describing_function([1e-3], 1000.0, model=model)
    with pytest.raises(TypeError, match="ProofMassSimulation"):
        pm.noise_floor(np.zeros((10, 6)))
    with pytest.raises(TypeError, match="rng"):
        pm.simulate_proof_mass_loop(None, 1.0, rng="seed", model=model)


# ----------------------------------------------------------------------------
# stiction compensation, stroke, closed-loop disturbance FRF
# ----------------------------------------------------------------------------
def test_stiction_compensation_shrinks_the_deadband(model):
    """3.4.2: a large gain at low velocity lets small commands break the mass free."""
    fr = pm.BearingFriction()
    comp = pm.StictionCompensation(gain=5.0, velocity=5e-3)
    dead = fr.static / model.k_p
    amps = [0.1 * dead, 0.5 * dead]                  # above dead/(1+gain) = 0.17 dead
    plain = pm.sine_describing_function(amps, 20.0, n_periods=8, model=model)
    boosted = pm.sine_describing_function(amps, 20.0, n_periods=8, model=model,
                                          stiction_compensation=comp)
    assert np.all(np.abs(plain["N"]) < 1e-12)
    assert np.abs(boosted["N"][0]) < 1e-12           # still below dead/(1+gain)
    assert np.abs(boosted["N"][1]) > 0.5
    # above the boost velocity the loop is the linear one: identical large-amplitude result
    big = 40 * dead
    a = pm.sine_describing_function([big], 20.0, n_periods=8, model=model)
    b = pm.sine_describing_function([big], 20.0, n_periods=8, model=model,
                                    stiction_compensation=comp)
    assert abs(a["N"][0] - b["N"][0]) < 0.02


def test_compensated_block_update_equals_step_by_step(model):
    n = 400
    kw = dict(disturbance="chirp", amplitude=3.0,
              command=np.c_[1e-3 * np.sin(9 * np.arange(n) / FS)], bearing_noise=0.05, rng=5,
              model=model, stiction_compensation=True)
    a = pm.simulate_proof_mass_loop(None, n / FS, **kw)
    b = pm.simulate_proof_mass_loop(None, n / FS, integrator="step", **kw)
    assert a.fast_periods > 0 and a.slow_periods > 0
    assert np.array_equal(a.stuck_fine, b.stuck_fine)
    assert np.max(np.abs(a.acc - b.acc)) <= 1e-6 * np.max(np.abs(b.acc))
    assert np.max(np.abs(a.motor_fine - b.motor_fine)) <= 1e-6 * np.max(np.abs(b.motor_fine))


def test_stroke_limits_the_command(model):
    n = 400
    cmd = np.c_[0.05 * np.sin(5 * np.arange(n) / FS)]
    sim = pm.simulate_proof_mass_loop(None, n / FS, command=cmd, stroke=0.0127, bearing_noise=0.0,
                                      model=model)
    assert np.max(np.abs(sim.command[:, 0])) == pytest.approx(0.0127)
    assert np.max(np.abs(sim.s_fine[:, 0])) < 0.0127 * 1.05


def test_disturbance_frf_open_and_closed(model, model_truth):
    """Linear limit: the FRFs are the discrete linear closed/open loops; nonlinear: damping survives."""
    Kd = _controller()
    w_lin = pm.disturbance_frf(Kd, 1.0, duration=10.24, friction=None, bearing_noise=0.0,
                               force_limit=None, model=model_truth)
    cl = closed_loop_discrete(truth.cfs_truth(), Kd, control_inputs=[3, 4, 5],
                              measured_outputs=[3, 4, 5], disturbance_inputs=[0])
    # same experiment through the exact discrete linear loop
    n = int(10.24 * FS)
    from cfs_support.experiment import chirp
    _, u = chirp(FS, 10.24)
    u = u / np.max(np.abs(u))
    t = np.arange(n) / FS
    y = control.forced_response(cl.sys, T=t, U=u[None, :]).outputs.T
    sel = (np.fft.rfftfreq(n, 1 / FS) >= 0.2 - 1e-12) & (np.fft.rfftfreq(n, 1 / FS) <= 20 + 1e-12)
    H = np.fft.rfft(y, axis=0)[sel] / np.fft.rfft(u)[sel][:, None]
    assert np.max(np.abs(w_lin.H_closed[:, :, 0] - H)) <= 1e-8 * np.max(np.abs(H))
    assert w_lin.H_open is not None and w_lin.rms_open.shape == w_lin.omega.shape
    with pytest.raises(ValueError, match="positive peak force"):
        pm.disturbance_frf(Kd, -1.0, model=model)
    with pytest.raises(ValueError, match="sets 'command'"):
        pm.disturbance_frf(Kd, 1.0, model=model, command=np.zeros(10))
    with pytest.raises(ValueError, match="sensors"):
        pm.disturbance_frf(Kd, 1.0, model=model, sensors=[7])


def _skyhook(c=2.0, eps=2.0):
    """Colocated 'skyhook' via the proof masses: d = -(c/m_p) a / (s + eps)^3 (force ~ -c v)."""
    k = control.ss(control.tf([-c / 0.15], np.polymul([1, eps], np.polymul([1, eps], [1, eps]))))
    return discretize(control.append(k, k, k), FS)


def test_stiction_costs_performance_at_small_disturbance(model):
    """7.2.4 / Fig. 7.5: the linear design damps the low modes; with stiction it does so only
    when the motion is large enough to keep the proof masses sliding."""
    Kd = _skyhook()
    w_band = [(5, 6.5), (9.5, 11)]

    def reduction(r):
        w = r.omega
        return np.array([np.max(r.rms_open[(w > a) & (w < b)]) / np.max(r.rms_closed[(w > a) & (w < b)])
                         for a, b in w_band])

    lin = reduction(pm.disturbance_frf(Kd, 1.0, duration=10.24, friction=None, bearing_noise=0.0,
                                       model=model))
    small = pm.disturbance_frf(Kd, 0.05, duration=10.24, model=model, rng=2)
    large = pm.disturbance_frf(Kd, 2.0, duration=10.24, model=model, rng=2)
    assert np.all(lin > 1.3)                                   # the linear loop damps modes 1-3
    assert np.allclose(reduction(large), lin, rtol=0.1)        # large motion: near-linear
    assert reduction(small)[1] < 0.85 * lin[1]                 # small motion: stiction costs damping
    assert np.all(small.stuck_fraction > large.stuck_fraction)
    assert not large.diverged and np.all(large.saturation_fraction == 0.0)


def test_fig_7_6_colocated_frf_corrupted_by_bearing_noise(model):
    """Fig. 7.6: the proof-mass-1 FRF is noisy at the colocated accelerometer 4, clean at 1-3."""
    kw = dict(duration=10.24, rng=4, model=model)
    clean = pm.measure_proof_mass_frf(5e-3, bearing_noise=0.0, **kw)
    noisy = pm.measure_proof_mass_frf(5e-3, n_avg=2, reference=clean, **kw)
    w = noisy.omega
    band = (w > 1) & (w < 15)
    err = np.median(np.abs(noisy.H[band, :, 0] - clean.H[band, :, 0]) / np.abs(clean.H[band, :, 0]),
                    axis=0)
    assert err[3] > 0.05
    assert err[3] > 20 * np.max(err[:3])
    assert np.allclose(noisy.H_ref, clean.H_ref)
    with pytest.raises(ValueError, match="n_avg"):
        pm.measure_proof_mass_frf(5e-3, n_avg=0, model=model)


def test_large_disturbance_with_finite_stroke_loses_performance(model):
    """7.2.4: 'When large disturbances are applied to the proof mass controller, it becomes
    unstable at higher frequencies' - with a finite travel the linear design loses its
    damping and adds high-frequency response (clipped commands)."""
    Kd = _skyhook()

    def summary(r):
        w = r.omega
        red = np.max(r.rms_open[(w > 9.5) & (w < 11)]) / np.max(r.rms_closed[(w > 9.5) & (w < 11)])
        return red, np.median(r.rms_closed[w > 60] / r.rms_open[w > 60])

    free_red, free_hi = summary(pm.disturbance_frf(Kd, 13.0, duration=10.24, model=model, rng=2))
    r = pm.disturbance_frf(Kd, 13.0, duration=10.24, model=model, rng=2, stroke=0.0127)
    lim_red, lim_hi = summary(r)
    assert np.allclose(r.peak_command, 0.0127)
    assert lim_red < 0.7 * free_red
    assert lim_hi > 3 * free_hi


@settings(max_examples=8, deadline=None)
@given(static=st.floats(0.05, 1.0), ratio=st.floats(0.3, 1.0), vs=st.floats(5e-4, 1e-2),
       off=st.lists(st.floats(-8e-3, 8e-3), min_size=3, max_size=3))
def test_passivity_for_any_friction_law(model, static, ratio, vs, off):
    """With d = 0 the coupled system only loses energy, whatever the friction parameters."""
    fr = pm.BearingFriction(static=static, coulomb=ratio * static, stribeck_velocity=vs, viscous=0.3)
    sim = pm.simulate_proof_mass_loop(None, 0.5, None, initial_offset=off, friction=fr,
                                      bearing_noise=0.0, force_limit=None, model=model,
                                      return_states=True)
    E = model.energy(sim.x_fine)
    assert np.all(np.diff(E) <= 1e-9 * max(E[0], 1e-12))
    assert np.all(sim.friction_work() >= -1e-12)
    assert np.all(np.abs(sim.friction_fine - fr.viscous * sim.v_fine) <= fr.static * (1 + 1e-9))
