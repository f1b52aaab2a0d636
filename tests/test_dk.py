"""Tests for cfs_support.dk (thesis 6.3.3-6.3.4: D-scale fits and D-K iteration)."""
import numpy as np
import pytest
import control
import scipy.optimize
from hypothesis import given, settings, strategies as st

from cfs_support import dk
from cfs_support import mu as mumod
from cfs_support.dk import closed_loop_frd, dk_iteration, dscale_system, fit_dscale, to_mu_structure
from cfs_support.synthesis import synthesis_setup

from _plants import flex_plant




W = np.logspace(-1, 3, 120)


# --------------------------------------------------------------------- D fits
@pytest.mark.parametrize("num,den", [
    ([3.0, 6.0], [1.0, 20.0]),                                  # order 1
    ([2.0, 62.0, 60.0], [1.0, 105.0, 500.0]),                   # order 2, real roots
    ([0.5, 0.5 * 3.0, 0.5 * 100.0], [1.0, 8.0, 16.0]),          # order 2, complex zeros
    (np.polymul([1, 1.0], [1, 4.0, 400.0]), np.polymul([1, 30.0], [1, 2.0, 25.0])),  # order 3
])
def test_dfit_recovers_known_min_phase_magnitude(num, den):
    true = control.tf(num, den)
    d = np.abs(true(1j * W)).ravel()
    order = len(den) - 1
    f = fit_dscale(W, d, order)
    assert f.order == order
    assert np.allclose(f.magnitude(), d, rtol=1e-5)
    assert np.allclose(np.abs(f.sys(1j * W)).ravel(), d, rtol=1e-5)
    assert np.allclose(np.sort_complex(f.poles), np.sort_complex(np.roots(den)), rtol=1e-3)
    assert np.allclose(np.sort_complex(f.zeros), np.sort_complex(np.roots(num)), rtol=1e-3)
    # off-grid too: the magnitude of a stable min-phase TF determines it
    w2 = np.array([0.05, 7.77, 2000.0])
    assert np.allclose(f.magnitude(w2), np.abs(true(1j * w2)).ravel(), rtol=1e-4)
    # inverse is D^-1
    assert np.allclose(np.abs(f.inverse(1j * W)).ravel(), 1 / d, rtol=1e-5)


def test_dfit_order0_is_weighted_log_mean():
    d = np.exp(np.linspace(-1, 2, W.size))
    f = fit_dscale(W, d, 0)
    assert f.sys.nstates == 0
    assert np.isclose(f.gain, np.exp(np.mean(np.log(d))))
    wts = np.zeros(W.size)
    wts[10] = 1.0
    assert np.isclose(fit_dscale(W, d, 0, weights=wts).gain, d[10])


@pytest.mark.parametrize("order", [0, 1, 2, 3, 4])
@settings(max_examples=2, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_dfit_is_stable_and_minimum_phase_and_no_worse_than_constant(order, seed):
    """Random rough D-scale data, two data sets per order (every order each run).

    Issue 12: this was 20 examples over a random order (12 s, 1/3 of the module); an order-3/4 fit is a
    24-start multi-start (0.2-1.8 s).  What a data set can break is the same at every draw: no worse
    than constant holds by construction (the unshifted start of ``_initial_thetas`` is the constant fit,
    and the trust-region steps never increase the cost), stability and minimum phase by the log-domain
    parametrisation within bounds (a bound-hitting root is what the axis-margin check would refuse), so
    two draws per order (before: ~4, and possibly none for some order) check the same properties.
    """
    rng = np.random.default_rng(seed)
    # rough, positive "D-scale data": smooth trend times noise
    logd = np.cumsum(rng.normal(0, 0.15, W.size)) + rng.normal(0, 0.05, W.size)
    d = np.exp(logd)
    f = fit_dscale(W, d, order)
    assert np.all(f.poles.real < 0) and np.all(f.zeros.real < 0)
    if f.sys.nstates:
        assert np.all(np.linalg.eigvals(f.sys.A).real < 0)
        assert np.all(np.linalg.eigvals(f.inverse.A).real < 0)
    f0 = fit_dscale(W, d, 0)
    assert f.log_rms <= f0.log_rms + 1e-9


def test_dfit_bad_inputs():
    d = np.ones(W.size)
    with pytest.raises(ValueError, match="order must be >= 0"):
        fit_dscale(W, d, -1)
    with pytest.raises(ValueError, match="order must be <= 4"):
        fit_dscale(W, d, 5)
    with pytest.raises(ValueError, match="integer"):
        fit_dscale(W, d, 1.5)
    with pytest.raises(ValueError, match="positive"):
        fit_dscale(W, -d, 1)
    with pytest.raises(ValueError, match="frequencies"):
        fit_dscale(W, d[:-1], 1)
    with pytest.raises(ValueError, match="strictly increasing"):
        fit_dscale(W[::-1], d, 1)
    with pytest.raises(ValueError, match="omega must be positive"):
        fit_dscale(np.linspace(0, 1, W.size), d, 1)


def test_dfit_rejects_unstable_result(monkeypatch):
    # force the optimiser to return a marginal pole (e^theta underflows to 0)
    def fake(fun, x0, **kw):
        class R:  # noqa: D401 - minimal stand-in
            pass
        r = R()
        r.x = np.array([0.0, 0.0, -800.0])
        r.cost = 0.0
        return r

    monkeypatch.setattr(scipy.optimize, "least_squares", fake)
    with pytest.raises(ValueError, match="imaginary-axis poles"):
        fit_dscale(W, np.ones(W.size), 1)


def test_dscale_system_assembles_blocks():
    s = to_mu_structure([(2, 2), (1, 1, "real"), (3, 3)])
    f1 = fit_dscale(W, np.abs(control.tf([1, 2], [1, 10])(1j * W)).ravel(), 1)
    f2 = fit_dscale(W, 2 * np.ones(W.size), 0)
    DL = dscale_system([f1, [f2], None], s, left=True)
    DRi = dscale_system([f1, [f2], None], s, left=False)
    H = DL(1j * 3.0)
    assert H.shape == (6, 6)
    assert np.allclose(np.diag(H)[:2], f1.sys(1j * 3.0))
    assert np.isclose(np.diag(H)[2], 2.0) and np.allclose(np.diag(H)[3:], 1.0)
    assert np.allclose(DRi(1j * 3.0) @ H, np.eye(6))


# --------------------------------------------------------------------- D-K
@pytest.fixture(scope="module")
def setup3():
    return synthesis_setup(flex_plant(), disturbance_gain=10.0, delay=1.5 / 200)


@pytest.fixture(scope="module")
def dk_run(setup3):
    return dk_iteration(setup3, W, n_iter=3, order=1, progress=False)


def test_dk_keeps_the_best_and_does_not_increase_best_mu(setup3, dk_run):
    r = dk_run
    peaks = [it.mu_peak for it in r.iterations]
    assert len(peaks) == 3
    assert r.best == int(np.argmin(peaks))
    assert r.mu_peak == min(peaks) <= peaks[0]
    # running best is non-increasing
    assert np.all(np.diff(np.minimum.accumulate(peaks)) <= 0)
    # D-K actually helps on this problem (mu rises above 1 with D = I)
    assert r.mu_peak < peaks[0]
    # records: gamma, rho, lower <= upper, state counts (6.5.5: order-1 fits of a
    # 3x3 additive and 3x3 multiplicative block add 2*(3+3) states)
    for it in r.iterations:
        assert 0 < it.rho < 1 and it.gamma > 0
        assert np.all(it.mu_lower <= it.mu_upper * (1 + 1e-9))
        assert it.d_data[-1] is None and it.d_data[0].shape == (W.size,)
    assert r.iterations[0].n_states_plant == setup3.P.nstates
    assert r.iterations[1].n_states_plant == setup3.P.nstates + 12
    assert r.K is r.iterations[r.best].K
    f = r.fits_from(0)[0]
    assert f.order == 1 and np.array_equal(f.data, r.iterations[0].d_data[0])
    assert r.fits_from(2) is None


def test_dk_mu_is_recomputable_from_returned_controller(setup3, dk_run):
    """Independent check: close the loop with the returned K and recompute mu."""
    r = dk_run
    M = setup3.P.lft(r.K, ny=setup3.nmeas, nu=setup3.ncon)
    Mf = np.moveaxis(M(1j * W), -1, 0)
    assert np.allclose(closed_loop_frd(M, W), Mf, rtol=1e-9, atol=1e-12)
    res = mumod.mu_bounds(Mf, to_mu_structure(setup3.blocks), progress=False)
    assert np.isclose(res.upper.max(), r.mu_peak, rtol=1e-3)
    # the upper bound is at least the lower bound and at most sigma_max(M)
    smax = np.linalg.norm(Mf, 2, axis=(1, 2))
    assert np.all(res.upper <= smax * (1 + 1e-6))


def test_dk_lower_bound_on_demand_is_mu_bounds_of_the_iteration(setup3, dk_run):
    """The iteration's mu_lower (computed when first read) is mu_bounds' lower bound of its own closed loop."""
    it = dk_run.iterations[-1]
    Mf = closed_loop_frd(setup3.P.lft(it.K, ny=setup3.nmeas, nu=setup3.ncon), W)
    ref = mumod.mu_bounds(Mf, to_mu_structure(setup3.blocks), progress=False)
    np.testing.assert_array_equal(it.mu_upper, ref.upper)
    np.testing.assert_array_equal(it.mu_lower, ref.lower)
    np.testing.assert_array_equal(it.mu.delta, ref.delta)


def test_dk_interrupt_returns_best_so_far(setup3, monkeypatch):
    real = mumod.mu_bounds
    calls = {"n": 0}

    def flaky(*a, **k):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return real(*a, **k)

    monkeypatch.setattr(dk, "mu_bounds", flaky)
    r = dk_iteration(setup3, W[::4], n_iter=3, order=0, progress=False)
    assert r.interrupted and len(r.iterations) == 1 and r.best == 0
    calls["n"] = 1  # next call (the first) raises -> nothing to return
    with pytest.raises(KeyboardInterrupt):
        dk_iteration(setup3, W[::4], n_iter=2, order=0, progress=False)


def test_dk_bad_inputs(setup3):
    with pytest.raises(ValueError, match="order must be a nonnegative integer"):
        dk_iteration(setup3, W, order=-1, progress=False)
    with pytest.raises(ValueError, match="one order per fitted block"):
        dk_iteration(setup3, W, order=[1, 1, 1], progress=False)
    with pytest.raises(ValueError, match="block structure covers"):
        dk_iteration(setup3.P, W, nmeas=3, ncon=3, blocks=[(3, 3), (6, 6)], progress=False)
    with pytest.raises(ValueError, match="nmeas, ncon and blocks"):
        dk_iteration(setup3.P, W, progress=False)
    with pytest.raises(ValueError, match="n_iter"):
        dk_iteration(setup3, W, n_iter=0, progress=False)


def test_dk_with_real_structural_block_runs_and_keeps_best():
    G0 = flex_plant()
    B = np.hstack([G0.B, G0.B[:, [2]]])
    C = np.vstack([G0.C, G0.C[[2]]])
    G = control.StateSpace(G0.A, B, C, np.zeros((4, 4)))
    S = synthesis_setup(G, control_inputs=[0, 1, 2], disturbance_gain=10.0,
                        structural={"inputs": [3], "outputs": [3], "kind": "repeated_real"})
    w = np.logspace(-1, 3, 25)
    r = dk_iteration(S, w, n_iter=2, order=[1, 1, 0], progress=False)
    assert r.structure.kinds[2] == "real"
    assert r.iterations[1].n_states_plant == S.P.nstates + 12  # order-0 fit on the real block
    assert r.iterations[0].d_data[2].shape == (w.size, 1)
    assert r.mu_peak == min(it.mu_peak for it in r.iterations)


def test_dk_stops_cleanly_if_a_later_k_step_fails(setup3, monkeypatch):
    """Every K-step after the first fails (all recoveries too): stop with the reason."""
    real = dk.hinfsyn_checked
    calls = {"n": 0}

    def failing(*a, **k):
        calls["n"] += 1
        if calls["n"] >= 2:
            raise ValueError("D12 (9x3) is rank deficient: rank 2 < 3")
        return real(*a, **k)

    monkeypatch.setattr(dk, "hinfsyn_checked", failing)
    r = dk_iteration(setup3, W[::4], n_iter=3, order=0, progress=False)
    assert len(r.iterations) == 1 and r.best == 0
    assert "rank deficient" in r.stopped_reason and "no recovery worked" in r.stopped_reason
    # the previous D (here D = I, which worked once) was tried as the last resort
    assert "the previous iteration's D (D = I)" in r.stopped_reason
    calls["n"] = 1
    with pytest.raises(ValueError, match="rank deficient"):
        dk_iteration(setup3, W[::4], n_iter=2, order=0, progress=False)


def test_dk_recovers_from_a_failed_k_step_and_records_it(setup3, monkeypatch):
    """One failing K-step (the first try of iteration 1): the iteration goes on, the
    recovery (a lower-order refit) is recorded, and the D used is the refitted one."""
    real = dk.hinfsyn_checked
    calls = {"n": 0}

    def failing_once(*a, **k):
        calls["n"] += 1
        if calls["n"] == 2:
            raise ValueError("no admissible gamma below 1e+08: simulated")
        return real(*a, **k)

    monkeypatch.setattr(dk, "hinfsyn_checked", failing_once)
    r = dk_iteration(setup3, W[::4], n_iter=3, order=1, fit_options={"corner_range": 3.0},
                     progress=False)
    assert len(r.iterations) == 3 and r.stopped_reason == ""
    assert r.recovered == [1]
    rec = r.iterations[1].recovery
    assert "simulated" in rec and "used D refit with lower order [0, 0]" in rec
    assert all(f.order == 0 for f in r.iterations[1].d_fits_used[:-1])
    assert r.iterations[2].recovery == ""
    assert r.iterations[1].n_states_plant == setup3.P.nstates          # order-0 D adds no states


def test_dk_rejects_an_ill_conditioned_k_step(setup3, monkeypatch):
    """A K-step whose achieved closed-loop norm exceeds its gamma is not used."""
    real = dk.hinfsyn_checked
    calls = {"n": 0}

    def bad_norm(*a, **k):
        calls["n"] += 1
        res = real(*a, **k)
        if calls["n"] == 2:
            res.clnorm = 2.0 * res.gamma
        return res

    monkeypatch.setattr(dk, "hinfsyn_checked", bad_norm)
    r = dk_iteration(setup3, W[::4], n_iter=2, order=0, progress=False)
    assert len(r.iterations) == 2 and r.recovered == [1]
    assert "exceeds gamma" in r.iterations[1].recovery
    assert "used the previous iteration's D" in r.iterations[1].recovery


def distillation_plant():
    """Skogestad & Postlethwaite (2005), Table 8.1: the distillation column of the
    mu-synthesis example, generalized plant [z_Delta; z_P; v] = P [w_Delta; w; u].

    G = G0 / (75 s + 1), input uncertainty weight W_I = (s + 0.2) / (0.5 s + 1) I,
    performance weight W_P = 0.5 (10 s + 1) / (10 s + 1e-5) I (integrator moved to
    1e-6 rad/s), v = -(w + G (u + w_Delta)).  States: [x_G (2), x_P (2), x_I (2)].
    """
    G0 = np.array([[87.8, -86.4], [108.2, -109.6]])
    Z, I = np.zeros((2, 2)), np.eye(2)
    A = np.block([[-I / 75, Z, Z], [G0, -1e-6 * I, Z], [Z, Z, -2 * I]])
    B = np.block([[I / 75, Z, I / 75], [Z, I, Z], [Z, Z, I]])
    C = np.block([[Z, Z, -3.6 * I], [0.5 * G0, 0.5 * (0.1 - 1e-6) * I, Z], [-G0, Z, Z]])
    D = np.block([[Z, Z, 2 * I], [Z, 0.5 * I, Z], [Z, -I, Z]])
    return control.StateSpace(A, B, C, D)


def test_dk_textbook_problem_runs_all_k_steps():
    """Two scalar input-uncertainty blocks and a 2x2 performance block, order-4 D fits:
    this stopped at K-step 4 ("no admissible gamma ... gamma too small for D11");
    now every K-step runs, recoveries are recorded, and the reported mu is the
    recomputable mu of the returned controller."""
    P = distillation_plant()
    # the plant is the textbook one: |G(0)| entries and the weights' DC / HF gains
    np.testing.assert_allclose(P.D[:2, 4:], 2 * np.eye(2))
    w = np.logspace(-3, 3, 61)
    blocks = [(1, 1), (1, 1), (2, 2)]
    r = dk_iteration(P, w, n_iter=4, order=4, nmeas=2, ncon=2, blocks=blocks, progress=False)
    assert len(r.iterations) == 4 and r.stopped_reason == ""
    for i in r.recovered:
        assert "K-step failed" in r.iterations[i].recovery or "D fit failed" in r.iterations[i].recovery
        assert "used " in r.iterations[i].recovery
    assert r.mu_peak == min(it.mu_peak for it in r.iterations) < r.iterations[0].mu_peak
    M = P.lft(r.K, ny=2, nu=2)
    assert np.all(np.linalg.eigvals(M.A).real < 0)
    res = mumod.mu_bounds(closed_loop_frd(M, w), blocks, progress=False)
    np.testing.assert_allclose(res.upper.max(), r.mu_peak, rtol=1e-6)


# ------------------------------------------------------- corner_range option
def test_dfit_corner_range_keeps_corners_near_the_grid():
    # data rising at the top of the grid, like the multiplicative-block D-scale
    # of notebook 06: an unconstrained fit puts its pole far above the grid
    w = np.logspace(0, np.log10(300), 80)
    true = control.tf([1.0, 40.0], [1.0, 1e5])
    d = 3000.0 * np.abs(true(1j * w)).ravel()
    free = fit_dscale(w, d, 1)
    assert np.max(np.abs(free.poles)) > 3 * w[-1]
    for cr in (3.0, 10.0):
        f = fit_dscale(w, d, 1, corner_range=cr)
        corners = np.abs(np.concatenate([f.poles, f.zeros]))
        assert np.all(corners <= cr * w[-1] * (1 + 1e-9)) and np.all(corners >= w[0] / cr * (1 - 1e-9))
        assert np.all(f.poles.real < 0) and np.all(f.zeros.real < 0)
        # bounded corners fit the data worse than the free fit, but not absurdly
        assert free.log_rms <= f.log_rms + 1e-12 < 1.0
    # a second-order factor is bounded through its natural frequency sqrt(p1 p2)
    # and its coefficient p1 + p2 <= e * corner_range * w_max
    f2 = fit_dscale(w, d, 2, corner_range=3.0)
    for r in (f2.poles, f2.zeros):
        assert np.sqrt(np.abs(np.prod(r))) <= 3.0 * w[-1] * (1 + 1e-9)
        assert np.all(np.abs(r) <= np.e * 3.0 * w[-1] * (1 + 1e-9))


def test_dfit_corner_range_bad_input():
    d = np.ones(W.size)
    for bad in (1.0, 0.5, np.inf, np.nan, True):
        with pytest.raises(ValueError, match="corner_range must be a finite factor > 1"):
            fit_dscale(W, d, 1, corner_range=bad)
    with pytest.raises(ValueError, match="corner_range must be a finite factor > 1"):
        fit_dscale(W, d, 0, corner_range=0.5)


def test_dk_passes_fit_options_to_the_d_fits(setup3):
    w = W[::4]
    r = dk_iteration(setup3, w, n_iter=2, order=1, fit_options={"corner_range": 2.0}, progress=False)
    for f in r.fits_from(0)[:-1]:
        corners = np.abs(np.concatenate([f.poles, f.zeros]))
        assert np.all(corners <= 2.0 * w[-1] * (1 + 1e-9)) and np.all(corners >= w[0] / 2.0 * (1 - 1e-9))
    with pytest.raises(ValueError, match="fit_options: unknown key"):
        dk_iteration(setup3, w, n_iter=2, fit_options={"weights": None}, progress=False)
