"""Tests for cfs_support.implementation (thesis 7.2.2: HSV reduction, modal form, ZOH, 200 Hz loop)."""
import numpy as np
import pytest
import scipy.linalg
import control

from cfs_support.implementation import (
    closed_loop_discrete, discretize, highest_mode_hz, implement_controller, modal_realization,
    reduce_controller,
)
from cfs_support.synthesis import hinfsyn_checked, synthesis_setup

from cfs_support.stability import Stability

from _plants import flex_plant




@pytest.fixture(scope="module")
def hinf_controller():
    S = synthesis_setup(flex_plant(), disturbance_gain=10.0, delay=1.5 / 200)
    return hinfsyn_checked(S.P, S.nmeas, S.ncon, rho_max=0.45).K


def frd(sys, w):
    return np.moveaxis(np.asarray(sys(1j * w)).reshape(sys.noutputs, sys.ninputs, -1), -1, 0)


def hinf_err(A, B):
    return max(np.linalg.norm(A[k] - B[k], 2) for k in range(A.shape[0]))


W = np.logspace(-2, 3.5, 1500)


def test_reduction_error_within_hsv_tail_bound(hinf_controller):
    K = hinf_controller
    full = reduce_controller(K)
    # HSVs agree with python-control's (stable controller).  python-control takes
    # sigma_i = sqrt(eig(Wc Wo)): the eigenvalues sigma_i^2 of the Gramian product
    # carry an absolute error of order n eps sigma_1^2, so sigma_i has the relative
    # error n eps (sigma_1/sigma_i)^2 / 2 -- below ~1e-7 sigma_1 they are noise and
    # may even come out negative (NaN after the sqrt; measured: 2 of 18 under the
    # Nehalem kernel, none under Haswell).  A NaN is a value below that resolution:
    # it is read as 0 (so the sort keeps the others aligned), and each comparison
    # uses rtol_i = 1e-6 + 4 n eps (sigma_1/sigma_i)^2 (measured: at most 4% of
    # rtol_i under Haswell, Sandybridge and Nehalem).
    ref = np.sort(np.nan_to_num(np.abs(control.hankel_singular_values(K)), nan=0.0))[::-1]
    big = full.hsv > 1e-6 * full.hsv[0]
    rtol = 1e-6 + 4 * K.nstates * np.finfo(float).eps * (full.hsv[0] / full.hsv[big]) ** 2
    assert np.all(np.abs(full.hsv[big] - ref[big]) <= rtol * ref[big])
    assert full.K.nstates == int(np.sum(full.hsv > 1e-4))
    for thr in (1e-4, 1e-3, 1e-2, 1.0):
        red = reduce_controller(K, thr)
        discarded = full.hsv[full.hsv <= thr]
        assert np.isclose(red.error_bound, 2 * discarded.sum())
        err = hinf_err(frd(K, W), frd(red.K, W))
        assert err <= red.error_bound * (1 + 1e-6) + 1e-12
        assert red.K.nstates == K.nstates - discarded.size


def test_reduction_keeps_unstable_part_exactly():
    # stable 6-state system plus an unstable pole at +0.5
    rng = np.random.default_rng(3)
    G = control.rss(6, 2, 2, strictly_proper=False)
    G = control.StateSpace(G.A - 0.1 * np.eye(6) - np.max(np.linalg.eigvals(G.A).real) * np.eye(6),
                           G.B, G.C, G.D)
    U = control.StateSpace([[0.5]], rng.standard_normal((1, 2)), rng.standard_normal((2, 1)),
                           np.zeros((2, 2)))
    K = control.parallel(G, U)
    red = reduce_controller(K, 1e-1)
    assert red.n_unstable == 1
    p = np.linalg.eigvals(red.K.A)
    assert np.min(np.abs(p - 0.5)) < 1e-8
    # error bound holds for the stable part (unstable part is exact)
    err = hinf_err(frd(K, W), frd(red.K, W))
    assert err <= red.error_bound * (1 + 1e-6) + 1e-10


def test_modal_form_is_block_diagonal_and_same_system(hinf_controller):
    K = reduce_controller(hinf_controller).K
    Km = modal_realization(K)
    A = Km.A
    # real block-diagonal: nothing outside 2x2 diagonal blocks
    n = A.shape[0]
    mask = np.zeros_like(A, dtype=bool)
    i = 0
    while i < n:
        b = 2 if i + 1 < n and abs(A[i + 1, i]) > 1e-12 else 1
        mask[i:i + b, i:i + b] = True
        i += b
    assert np.allclose(A[~mask], 0.0, atol=1e-9 * np.abs(A).max())
    assert np.allclose(frd(Km, W[::50]), frd(K, W[::50]), rtol=1e-7, atol=1e-10)


def test_discretization_matches_matrix_exponential(hinf_controller):
    K = reduce_controller(hinf_controller).K
    Kd = discretize(K, 200.0)
    T = 1 / 200.0
    n, m = K.nstates, K.ninputs
    E = scipy.linalg.expm(np.block([[K.A, K.B], [np.zeros((m, n + m))]]) * T)
    assert Kd.dt == T
    assert np.allclose(Kd.A, E[:n, :n], atol=1e-12)
    assert np.allclose(Kd.B, E[:n, n:], atol=1e-12)
    assert np.allclose(Kd.C, K.C) and np.allclose(Kd.D, K.D)
    Kd2 = control.c2d(K, T, "zoh")
    wv = np.array([1.0, 10.0, 300.0])
    z = np.exp(1j * wv * T)
    assert np.allclose(Kd(z), Kd2(z))


def _delay_bank(n, dt):
    z1 = control.ss(control.tf([1], [1, 0], dt))
    return control.append(*([z1] * n))


def test_closed_loop_matches_control_feedback(hinf_controller):
    G = flex_plant()
    Kd, red = implement_controller(hinf_controller)
    w = np.logspace(-1, 2.7, 60)
    res = closed_loop_discrete(G, Kd, omega=w)
    Gd = control.sample_system(G, Kd.dt, "zoh")
    L = control.feedback(Gd, _delay_bank(3, Kd.dt) * Kd, sign=1)
    z = np.exp(1j * w * Kd.dt)
    F = np.moveaxis(L(z), -1, 0)
    assert np.allclose(res.frd, F, rtol=1e-8, atol=1e-12 * np.abs(F).max())
    assert np.allclose(np.sort_complex(res.poles), np.sort_complex(L.poles()), atol=1e-7)
    assert res.stable and res.spectral_radius < 1
    # the controller damps the modes: peak response reduced (Fig. 7.1 style)
    assert np.abs(res.frd).max() < 0.2 * np.abs(res.frd_open).max()
    # without the computation delay, compare with feedback(Gd, Kd)
    res0 = closed_loop_discrete(G, Kd, omega=w, computation_delay=False)
    L0 = control.feedback(Gd, Kd, sign=1)
    assert np.allclose(res0.frd, np.moveaxis(L0(z), -1, 0), rtol=1e-8, atol=1e-12)
    # sign convention: u = -(-K) y is the same loop
    res_m = closed_loop_discrete(G, -Kd, omega=w, sign=-1)
    assert np.allclose(res_m.frd, res.frd)


def test_closed_loop_subchannels_and_instability_detected():
    G = flex_plant(accel=False)
    # collocated controller on input/output 0 only, from disturbance 2 to output 1
    Kc = control.StateSpace([[-50.0]], [[50.0]], [[-40.0]], [[0.0]])  # low-pass negative gain
    Kd = discretize(Kc, 200.0)
    w = np.array([1.0, 5.0])
    res = closed_loop_discrete(G, Kd, control_inputs=[0], measured_outputs=[0],
                               disturbance_inputs=[2], performance_outputs=[1], omega=w)
    assert res.frd.shape == (2, 1, 1)
    Gd = control.sample_system(G, Kd.dt)
    # independent: full closed loop with feedback on sub-channels via interconnection
    Gd_in = control.StateSpace(Gd.A, Gd.B[:, [0, 2]], Gd.C[[0, 1]], Gd.D[np.ix_([0, 1], [0, 2])], Kd.dt)
    Kfull = control.append(_delay_bank(1, Kd.dt) * Kd, control.ss([], [], [], [[0.0]], Kd.dt))
    L = control.feedback(Gd_in, Kfull, sign=1)
    z = np.exp(1j * w * Kd.dt)
    F = np.moveaxis(L(z), -1, 0)[:, 1:2, 1:2]
    assert np.allclose(res.frd, F, rtol=1e-9)
    # a large positive-feedback gain destabilises the loop and is reported
    bad = closed_loop_discrete(G, control.StateSpace([], [], [], 1e3 * np.eye(3), 0.005))
    assert not bad.stable and bad.spectral_radius > 1


def test_bad_inputs():
    G = flex_plant()
    Kd = control.StateSpace([], [], [], np.zeros((2, 3)), 0.005)
    with pytest.raises(ValueError, match=r"controller is 2x3 .* needs 3x3"):
        closed_loop_discrete(G, Kd)
    # highest mode ~1.5 Hz: 2 Hz sampling is below twice that
    Kslow = control.StateSpace([], [], [], np.zeros((3, 3)), 0.5)
    assert 1.4 < highest_mode_hz(G) < 1.6
    with pytest.raises(ValueError, match="below twice the highest modelled mode"):
        closed_loop_discrete(G, Kslow)
    with pytest.raises(ValueError, match="discrete-time controller"):
        closed_loop_discrete(G, control.StateSpace([], [], [], np.zeros((3, 3))))
    with pytest.raises(ValueError, match="hsv_threshold"):
        reduce_controller(G, -1.0)
    with pytest.raises(TypeError, match="StateSpace"):
        reduce_controller(np.eye(2))
    with pytest.raises(ValueError, match="fs"):
        discretize(G, 0.0)
    with pytest.raises(ValueError, match="continuous-time"):
        discretize(control.sample_system(G, 0.01))


def _hybrid_steady_state(G, Kd, w, cu, my, du, py, n_settle=3000, n_periods=4):
    """Independent check of ``disturbance="analog"``: time-step the sampled-data
    loop exactly (plant + an oscillator generating ``d(t) = cos(w t)``,
    discretised over each hold interval with one matrix exponential), with the
    one-sample computation delay, and read the complex amplitude of the
    sampled performance outputs at ``w`` from the steady state."""
    dt = float(Kd.dt)
    A, B, C, D = (np.asarray(X, float) for X in (G.A, G.B, G.C, G.D))
    n = A.shape[0]
    Bu, Bd = B[:, cu], B[:, du[0]]
    # augmented state [x, c, s] with c = cos(w t), s = sin(w t)
    Aa = np.zeros((n + 2, n + 2))
    Aa[:n, :n], Aa[:n, n] = A, Bd
    Aa[n, n + 1], Aa[n + 1, n] = -w, w
    M = np.zeros((n + 2 + len(cu), n + 2 + len(cu)))
    M[:n + 2, :n + 2], M[:n, n + 2:] = Aa, Bu
    E = scipy.linalg.expm(M * dt)
    Phi, Gam = E[:n + 2, :n + 2], E[:n + 2, n + 2:]
    Ak, Bk, Ck, Dk = (np.asarray(X, float) for X in (Kd.A, Kd.B, Kd.C, Kd.D))
    N = int(round(n_periods * 2 * np.pi / (w * dt)))
    xi = np.zeros(n + 2)
    xi[n] = 1.0
    xk, u = np.zeros(Ak.shape[0]), np.zeros(len(cu))
    zs = []
    for k in range(n_settle + N):
        x, c = xi[:n], xi[n]
        y = C[my] @ x + D[np.ix_(my, cu)] @ u + D[my, du[0]] * c
        if k >= n_settle:
            zs.append(C[py] @ x + D[np.ix_(py, cu)] @ u + D[py, du[0]] * c)
        v = Ck @ xk + Dk @ y
        xk = Ak @ xk + Bk @ y
        xi = Phi @ xi + Gam @ u
        u = v                                  # applied at the next sample
    zs = np.array(zs)
    t = (n_settle + np.arange(N)) * dt
    # least-squares fit of Re(H e^{jwt}) = a cos + b sin  ->  H = a - j b
    X = np.column_stack([np.cos(w * t), np.sin(w * t)])
    ab = np.linalg.lstsq(X, zs, rcond=None)[0]
    return ab[0] - 1j * ab[1]


@pytest.mark.parametrize("accel", [False, True])
def test_analog_disturbance_matches_time_domain_simulation(hinf_controller, accel):
    # with acceleration outputs the disturbance force has a direct feed-through
    G = flex_plant(accel=accel)
    if accel:   # colocated integral-of-acceleration (velocity) feedback, u = -2/(s+2) y
        Kd = discretize(control.ss(-2.0 * np.eye(3), np.eye(3), -2.0 * np.eye(3), np.zeros((3, 3))), 200.0)
    else:
        Kd, _ = implement_controller(hinf_controller)
    cu, my, du, py = [0, 1, 2], [0, 1, 2], [1], [0, 2]
    for w in (3.0, 9.0):
        res = closed_loop_discrete(G, Kd, control_inputs=cu, measured_outputs=my, disturbance_inputs=du,
                                   performance_outputs=py, omega=[w], disturbance="analog")
        ref = _hybrid_steady_state(G, Kd, w, cu, my, du, py)
        assert np.allclose(res.frd[0, :, 0], ref, rtol=2e-3, atol=1e-6 * np.abs(ref).max())
        # the open loop is the continuous response at the sampling instants
        assert np.allclose(res.frd_open[0], frd(G, np.array([w]))[0][np.ix_(py, du)])
        held = closed_loop_discrete(G, Kd, control_inputs=cu, measured_outputs=my, disturbance_inputs=du,
                                    performance_outputs=py, omega=[w])
        assert res.stable and held.stable == res.stable and np.allclose(held.poles, res.poles)
        # a held staircase is a different input (its hold lags by half a sample): the responses differ
        assert np.abs(held.frd[0, :, 0] - ref).max() > 1e-3 * np.abs(ref).max()


def test_analog_disturbance_bad_option():
    G = flex_plant()
    Kd = discretize(control.StateSpace([[-1.0]], [[1.0, 0, 0]], [[0.0], [0.0], [0.0]], np.zeros((3, 3))), 200.0)
    with pytest.raises(ValueError, match="disturbance must be"):
        closed_loop_discrete(G, Kd, omega=[1.0], disturbance="zoh")


def test_closed_loop_stability_classes():
    """The loop's class comes from cfs_support.stability: a free mass under no control is
    marginal (its rigid-body mode at z = 1), under velocity-like feedback stable."""
    rigid = control.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    Kzero = control.StateSpace([], [], [], [[0.0]], 1 / 200)
    res = closed_loop_discrete(rigid, Kzero)
    assert res.stability.kind is Stability.MARGINAL and not res.stable
    assert res.stability.rigid_body_modes == 1
    # lead compensator u = -K y on the free mass: all poles inside the unit circle
    Kd = discretize(control.ss(control.tf([-4.0, -4.0], [0.1, 1.0])), 200.0)
    ok = closed_loop_discrete(rigid, Kd)
    assert ok.stability.kind is Stability.STABLE and ok.stable and ok.spectral_radius < 1
