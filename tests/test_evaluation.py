"""Tests of cfs_support.evaluation (Chapter 7: peak reduction, poles nearest the axis).

References: closed-form peaks of second-order sections and poles placed by
hand (continuous and their exact z-plane images).
"""
import numpy as np
import pytest
import control

from cfs_support import evaluation as ev
from cfs_support.lft import frd


# ---------------------------------------------------------------------------
def _second_order(w0, zeta):
    return control.ss(control.tf([1.0], [1.0, 2 * zeta * w0, w0 ** 2]))


def test_peak_reduction_known_ratio():
    w = np.linspace(3.0, 25.0, 60001)
    op = frd(control.parallel(_second_order(5.0, 0.01), _second_order(20.0, 0.02)), w)
    cl = frd(control.parallel(_second_order(5.0, 0.1), _second_order(20.0, 0.02)), w)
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
    r1 = ev.peak_reduction(w1, frd(_second_order(5, 0.01), w1), frd(_second_order(5, 0.1), w1), [5])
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
