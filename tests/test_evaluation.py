"""Tests of cfs_support.evaluation (Chapter 7: peak reduction, poles nearest the axis).

References: closed-form peaks of second-order sections and poles placed by
hand (continuous and their exact z-plane images).
"""
import numpy as np
import pytest
import control

from cfs_support import evaluation as ev
from cfs_support.lft import frd
from cfs_support.stability import Stability


# ---------------------------------------------------------------------------
def _second_order(w0, zeta):
    return control.ss(control.tf([1.0], [1.0, 2 * zeta * w0, w0 ** 2]))


def _second_order_frd(w, *modes):
    """FRD (nf, 1, 1) of the sum of ``1 / (s^2 + 2 zeta w0 s + w0^2)`` over ``modes = (w0, zeta), ...``
    at ``s = j w``: the closed form of ``frd(parallel(_second_order(w0, zeta), ...), w)``
    (test_second_order_frd_is_the_state_space_frd), without a state-space evaluation per frequency
    (issue 12: 2.3 s of CPU on these 160 000-point grids)."""
    H = sum(1.0 / (w0 ** 2 - w ** 2 + 2j * zeta * w0 * w) for w0, zeta in modes)
    return H[:, None, None]


def test_second_order_frd_is_the_state_space_frd():
    w = np.linspace(3.0, 25.0, 301)
    for modes in (((5.0, 0.01), (20.0, 0.02)), ((5.0, 0.1), (20.0, 0.02)), ((5.0, 0.01),)):
        sys = _second_order(*modes[0])
        for m in modes[1:]:
            sys = control.parallel(sys, _second_order(*m))
        # both are backward-stable evaluations of the same rational function; the relative error is
        # eps times the cancellation between the two modes (|H| spans 4e3 on this grid): measured 2.3e-14
        np.testing.assert_allclose(_second_order_frd(w, *modes), frd(sys, w), rtol=1e-11)


def test_peak_reduction_known_ratio():
    w = np.linspace(3.0, 25.0, 60001)
    op = _second_order_frd(w, (5.0, 0.01), (20.0, 0.02))
    cl = _second_order_frd(w, (5.0, 0.1), (20.0, 0.02))
    r = ev.peak_reduction(w, op[:, 0, 0], cl[:, 0, 0], [5.0, 20.0], halfwidth=0.1)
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
    r1 = ev.peak_reduction(w1, _second_order_frd(w1, (5.0, 0.01)), _second_order_frd(w1, (5.0, 0.1)), [5])
    assert r1.ratio[0] == pytest.approx(exact, rel=1e-5)
    assert r1.ratio_db[0] == pytest.approx(20 * np.log10(exact), rel=1e-5)
    # MIMO rms sum: two identical channels give the same ratio
    op2 = np.concatenate([op, 2 * op], axis=1)
    cl2 = np.concatenate([cl, 2 * cl], axis=1)
    r2 = ev.peak_reduction(w, op2, cl2, [5.0], combine="rms")
    assert r2.ratio[0] == pytest.approx(r.ratio[0], rel=1e-12)
    assert r2.open_peak[0] == pytest.approx(np.sqrt(5) * r.open_peak[0], rel=1e-12)
    r3 = ev.peak_reduction(w, op2, cl2, [5.0], outputs=[1])
    assert r3.open_peak[0] == pytest.approx(2 * r.open_peak[0], rel=1e-12)


def test_peak_reduction_bad_input():
    w = np.linspace(1, 10, 50)
    H = np.ones(50)
    with pytest.raises(ValueError, match="no frequency of the grid"):
        ev.peak_reduction(w, H, H, [30.0])
    with pytest.raises(ValueError, match="frequencies but the frequency grid"):
        ev.peak_reduction(w, H[:40], H, [5.0])
    with pytest.raises(ValueError, match="strictly increasing"):
        ev.peak_reduction(w[::-1], H, H, [5.0])
    with pytest.raises(ValueError, match="halfwidth"):
        ev.peak_reduction(w, H, H, [5.0], halfwidth=1.5)
    with pytest.raises(ValueError, match="combine"):
        ev.peak_reduction(w, H, H, [5.0], combine="mean")
    with pytest.raises(ValueError, match="zero"):
        ev.peak_reduction(w, H, 0 * H, [5.0])


def test_nearest_axis_poles_continuous_and_discrete():
    s = np.array([-0.05 + 5j, -0.05 - 5j, -1 + 20j, -1 - 20j, -0.2 + 9j, -0.2 - 9j, -3.0])
    r = ev.nearest_axis_poles(s, n=2)
    assert np.allclose(r.poles, [-0.05 + 5j, -0.2 + 9j]) and r.stable
    assert np.allclose(r.damping, [0.05 / abs(s[0]), 0.2 / abs(s[4])])
    dt = 1 / 200
    z = np.exp(s * dt)
    rd = ev.nearest_axis_poles(z, n=3, dt=dt)
    assert np.allclose(rd.s, [-0.05 + 5j, -0.2 + 9j, -1 + 20j], atol=1e-9)
    assert np.allclose(rd.frequency, np.abs(rd.s))
    # from systems
    G = control.parallel(_second_order(5, 0.01), _second_order(12, 0.2))
    rs = ev.nearest_axis_poles(G, n=1)
    assert rs.frequency[0] == pytest.approx(5.0) and rs.damping[0] == pytest.approx(0.01)
    Gd = control.sample_system(G, dt, method="zoh")
    rz = ev.nearest_axis_poles(Gd, n=2)
    assert np.allclose(rz.frequency, [5.0, 12.0]) and np.allclose(rz.damping, [0.01, 0.2])
    unst = ev.nearest_axis_poles([0.1 + 3j, 0.1 - 3j, -1.0], n=1)
    assert not unst.stable and unst.damping[0] < 0
    with pytest.raises(ValueError, match="positive integer"):
        ev.nearest_axis_poles(s, n=0)


def test_least_damped_near():
    s = np.array([-0.05 + 5j, -0.05 - 5j, -0.3 + 11j, -0.3 - 11j, -0.02 + 11.8j, -0.02 - 11.8j, -1 + 20j, -1 - 20j])
    f, z = ev.least_damped_near(s, 11.5)
    assert f == pytest.approx(abs(s[4])) and z == pytest.approx(0.02 / abs(s[4]))
    dt = 1 / 200
    fd, zd = ev.least_damped_near(np.exp(s * dt), 11.5, dt=dt)
    assert fd == pytest.approx(f) and zd == pytest.approx(z)
    # an empty window falls back to the nearest pole
    f2, _ = ev.least_damped_near(s, 30.0, halfwidth=1.0)
    assert f2 == pytest.approx(abs(s[6]))
    G = control.parallel(_second_order(5, 0.01), _second_order(12, 0.2))
    assert ev.least_damped_near(G, 12.0) == pytest.approx((12.0, 0.2))
    with pytest.raises(ValueError, match="positive"):
        ev.least_damped_near(s, -1.0)


def test_nearest_axis_poles_stability_class():
    rigid = control.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    G = control.append(rigid, _second_order(5, 0.01))
    for sys_ in (G, control.sample_system(G, 1 / 200)):
        ap = ev.nearest_axis_poles(sys_, n=2)
        assert ap.stability.kind is Stability.MARGINAL and not ap.stable
        assert ap.stability.rigid_body_modes == 1 and ap.stability.structure_checked
    ap = ev.nearest_axis_poles(np.array([2j, -2j, -1.0]), n=1)
    assert ap.stability.kind is Stability.MARGINAL and not ap.stability.structure_checked
    assert ev.nearest_axis_poles(_second_order(5, 0.01)).stability.kind is Stability.STABLE


def test_response_peaks_finds_the_modal_peaks():
    w = np.linspace(1.0, 20.0, 2000)
    modes = (3.0, 8.0, 15.0)
    r = sum(np.abs(1.0 / (m ** 2 - w ** 2 + 2j * 0.02 * m * w)) for m in modes)
    pk = ev.response_peaks(r)
    assert np.allclose(w[pk], modes, rtol=5e-3)
    # a flat curve has no peaks; a higher prominence threshold drops the weak ones
    assert ev.response_peaks(np.ones(50)).size == 0
    assert ev.response_peaks(r, prominence=50.0).size == 0
    with pytest.raises(ValueError, match="positive finite"):
        ev.response_peaks(np.array([1.0, -1.0, 2.0]))
    with pytest.raises(ValueError, match="prominence"):
        ev.response_peaks(r, prominence=0.0)
