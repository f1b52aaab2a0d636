"""Tests of cfs_support.control_design (the Chapter 7 design flow)."""
import warnings

import numpy as np
import pytest
import control

from cfs_support import control_design as cd
from cfs_support.assembly import chain_mdk, mdk_statespace
from cfs_support.dk import closed_loop_frd
from cfs_support.modal import ModalModel

from _plants import flex_plant


# ---------------------------------------------------------------- clamp_channels_frd
def _mass_spring_accelerance(omega):
    """Two masses joined by a spring, force/acceleration at both (colocated, exact)."""
    M, D, K = chain_mdk([1.0, 2.0], [0.0, 0.0], [0.0, 50.0])   # free-free: ground spring 0
    D = 0.001 * K
    G = mdk_statespace(M, D, K, outputs=("acceleration",))
    return G, closed_loop_frd(G, omega)


def test_clamp_equals_constrained_structure():
    """Clamping mass 2 (a_2 = 0) leaves mass 1 on the spring to ground: a_1/f_1 = -w^2/(k - m w^2 + j w d)."""
    w = np.linspace(1.0, 20.0, 50)
    _, H = _mass_spring_accelerance(w)
    Hk = cd.clamp_channels_frd(H, keep=[0], clamp=[1])
    expected = -w ** 2 / (50.0 - 1.0 * w ** 2 + 1j * w * 0.05)
    np.testing.assert_allclose(Hk[:, 0, 0], expected, rtol=1e-9)


def test_clamp_nothing_returns_submatrix():
    w = np.linspace(1.0, 5.0, 4)
    _, H = _mass_spring_accelerance(w)
    np.testing.assert_allclose(cd.clamp_channels_frd(H, [1], []), H[:, 1:, 1:])


def test_clamp_bad_input():
    w = np.linspace(1.0, 5.0, 4)
    _, H = _mass_spring_accelerance(w)
    with pytest.raises(ValueError, match="disjoint"):
        cd.clamp_channels_frd(H, [0], [0])
    with pytest.raises(ValueError, match="square"):
        cd.clamp_channels_frd(H[:, :, :1], [0], [])
    Hs = H.copy()
    Hs[2, 1, 1] = 0.0
    with pytest.raises(ValueError, match="singular at frequency index 2"):
        cd.clamp_channels_frd(Hs, [0], [1])


# ---------------------------------------------------------------- double differentiator
def test_double_differentiator_exact():
    w = np.geomspace(1.0, 50.0, 100)
    fit = cd.double_differentiator_fit(w, 0.3 * w ** 2)
    assert fit.gain == pytest.approx(0.3, rel=1e-12)
    assert fit.slope == pytest.approx(2.0, abs=1e-10)
    assert fit.rms_db < 1e-9 and fit.max_db < 1e-9


def test_double_differentiator_deviation_in_db():
    """A factor-of-10 step halfway: deviations are +-10 dB about the geometric mean."""
    w = np.geomspace(1.0, 100.0, 200)
    m = w ** 2 * np.where(w < 10.0, 1.0, 10.0)
    fit = cd.double_differentiator_fit(w, m)
    assert fit.max_db == pytest.approx(10.0, rel=1e-6)
    assert fit.rms_db == pytest.approx(10.0, rel=1e-6)


def test_double_differentiator_bad_input():
    w = np.geomspace(1.0, 10.0, 5)
    with pytest.raises(ValueError, match="positive"):
        cd.double_differentiator_fit(w, -np.ones(5))
    with pytest.raises(ValueError, match="shape"):
        cd.double_differentiator_fit(w, np.ones(4))
    with pytest.raises(ValueError, match="fewer than two"):
        cd.double_differentiator_fit(w, np.ones(5), band=(20.0, 30.0))


# ---------------------------------------------------------------- identification
def test_identify_cfs_model_recovers_modes():
    """Noise-free data of a known 2-mode model with a proof-mass-like actuator column."""
    true = ModalModel(f=np.array([4.0, 9.0]), zeta=np.array([0.02, 0.015]),
                      c=np.array([[1.0, 0.5], [0.4, -1.0]]), b=np.array([[0.8, 0.3, 0.5], [0.2, -0.6, 0.4]]),
                      residual=np.zeros((2, 3)), actuator_inputs=(2,), actuator_poles=np.array([[60.0, 90.0]]))
    w = np.linspace(1.0, 20.0, 200)
    H = true.frd(w)
    m = cd.identify_cfs_model(w, H, 2, voice_coil_columns=(0, 1), proof_mass_column=2, max_nfev=100)
    np.testing.assert_allclose(np.sort(m.f), [4.0, 9.0], rtol=1e-4)
    err = np.linalg.norm(m.frd(w) - H) / np.linalg.norm(H)
    assert err < 1e-3


def test_identify_bad_columns():
    w = np.linspace(1.0, 20.0, 10)
    H = np.ones((10, 2, 3), complex)
    with pytest.raises(ValueError, match="voice_coil_columns"):
        cd.identify_cfs_model(w, H, 1, voice_coil_columns=(5,))
    with pytest.raises(ValueError, match="proof_mass_column"):
        cd.identify_cfs_model(w, H, 1, voice_coil_columns=(0,), proof_mass_column=0, max_nfev=2)


# ---------------------------------------------------------------- design and implementation
def test_design_and_implement_on_chain():
    """Design on a 3-mass chain (displacement sensing), evaluate on the same plant at 200 Hz."""
    G = flex_plant(3, accel=False)
    w = np.geomspace(0.5, 100.0, 40)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        des = cd.design_controller(G, w, n_iter=1, control_inputs=[0, 1], disturbance_inputs=[2],
                                   measured_outputs=[0, 1], performance_outputs=[0, 1],
                                   additive=0.06, multiplicative=0.06, delay=1.5 / 200.0)
        imp = cd.implement_and_evaluate(des.K, G, fs=200.0, control_inputs=[0, 1], measured_outputs=[0, 1],
                                        disturbance_inputs=[2], performance_outputs=[0, 1],
                                        omega=np.linspace(1.0, 20.0, 100))
    assert des.mu_peak > 0 and des.K.ninputs == 2 and des.K.noutputs == 2
    assert imp.loop.stable
    assert imp.n_states_after <= imp.n_states_before == des.K.nstates
    assert imp.Kd.dt == pytest.approx(1 / 200.0)
    # reusing the implemented controller gives the same loop
    imp2 = cd.implement_and_evaluate(des.K, G, Kd=imp.Kd, control_inputs=[0, 1], measured_outputs=[0, 1],
                                     disturbance_inputs=[2], performance_outputs=[0, 1])
    np.testing.assert_allclose(np.sort(np.abs(imp2.loop.poles)), np.sort(np.abs(imp.loop.poles)))


# ---------------------------------------------------------------- residualize_fast_modes
def test_residualize_fast_modes_keeps_dc_and_slow_modes():
    """A stiff spring (mode far above the band) is removed; DC gain and the slow modes are kept."""
    M, D, K = chain_mdk([1.0, 0.01], [0.0, 0.0], [40.0, 4.0e5])   # second mode ~1 kHz, zeta ~3 %
    D = 1e-5 * K + 0.01 * M
    G = mdk_statespace(M, D, K, outputs=("displacement",))
    Gr, removed = cd.residualize_fast_modes(G, 100.0)
    assert Gr.nstates == G.nstates - 2
    assert removed.size == 2 and np.all(removed > 100.0)
    np.testing.assert_allclose(np.asarray(Gr.dcgain()), np.asarray(G.dcgain()), rtol=1e-8)
    slow = np.sort(np.abs(np.linalg.eigvals(Gr.A)))
    assert np.max(slow) < 2 * np.pi * 100.0
    w = np.linspace(0.5, 20.0, 50)
    Hr, H = closed_loop_frd(Gr, w), closed_loop_frd(G, w)
    assert np.linalg.norm(Hr - H) / np.linalg.norm(H) < 1e-3
    # nothing to remove: the same system back
    G2, rem2 = cd.residualize_fast_modes(Gr, 100.0)
    assert rem2.size == 0 and G2.nstates == Gr.nstates


def test_residualize_bad_input():
    G = flex_plant(2)
    with pytest.raises(ValueError, match="positive frequency"):
        cd.residualize_fast_modes(G, -1.0)
    with pytest.raises(TypeError, match="continuous-time"):
        cd.residualize_fast_modes(control.c2d(G, 0.01), 10.0)


def test_rigid_body_headroom_of_a_resonance_on_a_line():
    # c w^2 line times a single resonance |1 + a w^2/(wn^2 - w^2 + 2j z wn w)|: the peak height over
    # the line is known in closed form near wn
    w = np.linspace(2.0, 30.0, 20001)
    c, wn, z, a = 0.2, 10.0, 0.01, 0.5
    res = 1.0 + a * w ** 2 / (wn ** 2 - w ** 2 + 2j * z * wn * w)
    m = c * w ** 2 * np.abs(res)
    h = cd.rigid_body_headroom(w, m, c, [wn])
    k = np.argmax(m * (np.abs(w - wn) <= 1.0))
    assert h[0] == pytest.approx(np.abs(res[k]), rel=1e-12)
    assert h[0] == pytest.approx(a / (2 * z), rel=0.02)      # the resonance's own peak, a / (2 zeta)
    # on the line itself there is no headroom
    assert cd.rigid_body_headroom(w, c * w ** 2, c, [5.0, 20.0]) == pytest.approx([1.0, 1.0])


def test_rigid_body_headroom_bad_input():
    w = np.linspace(1.0, 10.0, 50)
    with pytest.raises(ValueError, match="gain"):
        cd.rigid_body_headroom(w, np.ones(50), 0.0, [5.0])
    with pytest.raises(ValueError, match="no grid frequency"):
        cd.rigid_body_headroom(w, np.ones(50), 1.0, [50.0])
    with pytest.raises(ValueError, match="shape"):
        cd.rigid_body_headroom(w, np.ones(49), 1.0, [5.0])


# ---------------------------------------------------------------- implement_on_plants, stability_near_mode
def _chain_design():
    G = flex_plant(3, accel=False)
    w = np.geomspace(0.5, 100.0, 40)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        des = cd.design_controller(G, w, n_iter=1, control_inputs=[0, 1], disturbance_inputs=[2],
                                   measured_outputs=[0, 1], performance_outputs=[0, 1],
                                   additive=0.06, multiplicative=0.06, delay=1.5 / 200.0)
    return G, des


_LOOP = dict(control_inputs=[0, 1], measured_outputs=[0, 1], disturbance_inputs=[2], performance_outputs=[0, 1])


def test_implement_on_plants_is_one_implementation_reused():
    """The first plant implements the controller; every loop equals implement_and_evaluate with that Kd."""
    G, des = _chain_design()
    G2 = flex_plant(3, accel=False) * 1.0
    G2 = control.ss(G2.A * 1.1, G2.B, G2.C, G2.D)          # a stiffer variant of the same chain
    imps = cd.implement_on_plants(des.K, [G, G2], fs=200.0, **_LOOP)
    ref0 = cd.implement_and_evaluate(des.K, G, fs=200.0, **_LOOP)
    ref1 = cd.implement_and_evaluate(des.K, G2, Kd=ref0.Kd, **_LOOP)
    assert imps[0].Kd is imps[1].Kd
    np.testing.assert_array_equal(imps[0].Kd.A, ref0.Kd.A)
    np.testing.assert_array_equal(np.sort_complex(imps[1].loop.poles), np.sort_complex(ref1.loop.poles))
    assert imps[1].reduction is None and imps[0].reduction is not None
    with pytest.raises(ValueError, match="plants is empty"):
        cd.implement_on_plants(des.K, [])


def test_stability_near_mode_matches_the_loop_and_least_damped_pole():
    from cfs_support.evaluation import least_damped_near
    from cfs_support.implementation import closed_loop_discrete

    G, des = _chain_design()
    Kd = cd.implement_and_evaluate(des.K, G, fs=200.0, **_LOOP).Kd
    w_mode = float(np.sort(np.abs(np.linalg.eigvals(G.A)))[0])
    zero = control.ss(np.zeros((1, 1)), np.zeros((1, 2)), np.zeros((2, 1)), np.zeros((2, 2)), 1 / 200.0)
    with np.errstate(divide="ignore", invalid="ignore"):   # the delay states of the zero controller sit at z = 0
        out = cd.stability_near_mode((G, w_mode), [Kd, zero], fs=200.0, **_LOOP)
    lp = closed_loop_discrete(G, Kd, **_LOOP)
    assert out[0] == (bool(lp.stable), least_damped_near(lp.poles, w_mode, dt=1 / 200.0)[1])
    # no controller: the open-loop plant's own damping of that mode (Rayleigh damping, positive)
    z_open = least_damped_near(np.linalg.eigvals(G.A), w_mode)[1]
    assert out[1][0] and out[1][1] == pytest.approx(z_open, rel=1e-6)
    with pytest.raises(TypeError, match="pair"):
        cd.stability_near_mode(G, [Kd])


def _fake_design(mu):
    return cd.Design(setup=None, dk=None, K=None, mu_peak=float(mu))


@pytest.mark.parametrize("n_steps", [0, 3, 6])
def test_robust_performance_level_brackets_the_mu_1_level(n_steps):
    """mu = 2 level (monotone): the level found passes, and the bracket shrinks as 10**(1/2**n)."""
    s = cd.robust_performance_level(lambda lv: _fake_design(2.0 * lv), high=1.0, low=0.1, n_steps=n_steps)
    assert s.met and s.design.mu_peak <= 1.0 and s.level <= 0.5
    assert s.level >= 0.5 / 10.0 ** (1.0 / 2 ** n_steps) * (1 - 1e-12)
    assert s.levels[:2] == [1.0, 0.1] and len(s.levels) == 2 + n_steps
    assert s.mu_peaks == [2.0 * lv for lv in s.levels]


def test_robust_performance_level_ends():
    s = cd.robust_performance_level(lambda lv: _fake_design(0.9), n_steps=4)
    assert s.met and s.level == 1.0 and s.levels == [1.0]          # the nominal level already meets mu <= 1
    s = cd.robust_performance_level(lambda lv: _fake_design(1.5), low=0.2, n_steps=4)
    assert not s.met and s.level == 0.2 and s.levels == [1.0, 0.2]  # never met: says so
    for kw in ({"low": 0.0}, {"low": 2.0}, {"n_steps": -1}, {"n_steps": 1.5}, {"target": 0.0}):
        with pytest.raises(ValueError):
            cd.robust_performance_level(lambda lv: _fake_design(1.0), **kw)
    with pytest.raises(TypeError, match="callable"):
        cd.robust_performance_level(None)
