"""Tests of cfs_support.docking_map on a synthetic plant family whose stability boundary is known analytically.

The plant ``G(s) = g a / (s + a)`` under the static controller ``K = 1`` (positive feedback) in the
delayed 200 Hz loop of :func:`cfs_support.implementation.closed_loop_discrete`: with ``p = exp(-a T)``
the ZOH plant is ``g (1 - p) / (z - p)`` and the loop's characteristic polynomial (plant state and the
one-sample delay) is ``z^2 - p z - g (1 - p)``.  Jury's conditions give the exact stable set
``-1/(1 - p) < g < 1``; the pole that starts at ``p`` reaches ``z = 1`` at the loop gain ``k = 1/g``
and leaves with ``dz/dk = g (1 - p) / p``.
"""
from __future__ import annotations

import math

import control
import numpy as np
import pytest

from cfs_support import docking_map as dm
from cfs_support.sweep import SweepError

FS = 200.0
DT = 1.0 / FS


def first_order(gain: float, pole: float) -> dm.DockedPoint:
    """The synthetic docked plant: g a/(s + a); its 'mode' is the real pole at a."""
    return dm.DockedPoint(control.ss([[-pole]], [[pole * gain]], [[1.0]], [[0.0]]), pole)


def static_controller(k: float = 1.0) -> control.StateSpace:
    """u = k y, with one decoupled controller state at z = 0.5 (it never moves)."""
    return control.ss([[0.5]], [[0.0]], [[0.0]], [[k]], DT)


def analytic_stable(gain: float, pole: float) -> bool:
    p = math.exp(-pole * DT)
    return -1.0 / (1.0 - p) < gain < 1.0


def analytic_root(gain: float, pole: float) -> complex:
    """The closed-loop root that continues the plant pole p (the larger-modulus root for g > 0)."""
    p = math.exp(-pole * DT)
    disc = complex(p * p + 4.0 * gain * (1.0 - p))
    r = np.array([(p + np.sqrt(disc)) / 2, (p - np.sqrt(disc)) / 2])
    return complex(r[np.argmax(np.abs(r))])


POLES = [5.0, 40.0]


def gains_off_boundary(pole: float) -> list[float]:
    lo = -1.0 / (1.0 - math.exp(-pole * DT))
    # both sides of both boundaries, well away from them (relative 2 %), plus interior points
    return sorted({1.02 * lo, 0.98 * lo, 0.5 * lo, -0.3, 0.2, 0.7, 0.98, 1.02, 1.5})


@pytest.mark.parametrize("pole", POLES)
def test_map_stability_equals_jury_conditions(pole):
    gains = gains_off_boundary(pole)
    # window (0, 2a): holds the continued root (|s| <= a for g > 0), not the other root or the controller state
    M = dm.docking_map(first_order, {"gain": gains, "pole": [pole]}, {"K": static_controller()},
                       n_jobs=1, progress=False, halfwidth=pole)
    expected = np.array([analytic_stable(g, pole) for g in gains])
    assert np.array_equal(M.stable[:, 0], expected)
    assert expected.any() and not expected.all()           # both sides of the boundary are on the grid
    assert M.fraction_unstable("K") == pytest.approx(np.mean(~expected))
    # the map's mode pole is the analytic continuation of the plant pole (where that root is the least damped)
    for i, g in enumerate(gains):
        if g > 0:
            s = np.log(analytic_root(g, pole)) / DT
            assert M.mode_real[i, 0] == pytest.approx(s.real, rel=1e-8, abs=1e-8 * pole)
    assert np.allclose(M.open_frequency, pole)
    assert M.grid("K").shape == (len(gains), 1)
    assert np.array_equal(M.values("gain"), np.array(gains))


def test_map_is_deterministic_and_order_independent():
    axes = {"gain": gains_off_boundary(5.0), "pole": POLES}
    ctrl = {"K": static_controller(), "half": static_controller(0.5)}
    serial = dm.docking_map(first_order, axes, ctrl, n_jobs=1, progress=False, halfwidth=1e6)
    parallel = dm.docking_map(first_order, axes, ctrl, n_jobs=2, progress=False, halfwidth=1e6)
    rev = dm.docking_map(first_order, {k: v[::-1] for k, v in reversed(list(axes.items()))}, ctrl, n_jobs=2,
                         progress=False, halfwidth=1e6)
    for attr in ("stable", "kind", "max_real", "mode_frequency", "mode_damping", "mode_real", "open_damping"):
        assert np.array_equal(getattr(serial, attr), getattr(parallel, attr)), attr
    key = lambda p: (p["gain"], p["pole"])  # noqa: E731
    index = {key(p): i for i, p in enumerate(rev.points)}
    for i, p in enumerate(serial.points):
        j = index[key(p)]
        assert np.array_equal(serial.stable[i], rev.stable[j])
        assert np.array_equal(serial.mode_real[i], rev.mode_real[j])
    # halving the controller is halving the plant gain: the same Jury boundary
    half = np.array([analytic_stable(0.5 * p["gain"], p["pole"]) for p in serial.points])
    assert np.array_equal(serial.stable[:, 1], half)


@pytest.mark.parametrize("gain", [0.5, 0.8])
def test_gain_locus_margin_and_exact_departure(gain):
    pole = 5.0
    p = math.exp(-pole * DT)
    pt = first_order(gain, pole)
    gl = dm.gain_locus(pt.plant, static_controller(), pt.mode_frequency, np.linspace(0.0, 3.0, 301))
    # departure: dz/dk = g (1 - p)/p exactly, ds/dk = dz/dk / (z T): real and positive (phase 0: towards instability)
    dz = gain * (1 - p) / p
    assert gl.slope == pytest.approx(dz / (p * DT), rel=1e-9)
    assert gl.phase_deg == pytest.approx(0.0, abs=1e-6)
    assert gl.predicted_real == pytest.approx(-pole + dz / (p * DT), rel=1e-9)
    # the locus is the analytic root, and it reaches z = 1 at k = 1/g (linear interpolation of |z| on a
    # 0.01 grid: the error is of order h^2 |d2|z|/dk2| ~ 1e-5 here)
    for k, z in zip(gl.gains[::50], gl.z[::50]):
        assert z == pytest.approx(analytic_root(k * gain, pole), rel=1e-9, abs=1e-12)
    assert gl.margin == pytest.approx(1.0 / gain, rel=1e-4)
    # a gain range that stays inside has no margin
    gl2 = dm.gain_locus(pt.plant, static_controller(), pt.mode_frequency, np.linspace(0.0, 0.5 / gain, 11))
    assert math.isinf(gl2.margin)


def test_bad_inputs():
    K = static_controller()
    with pytest.raises(TypeError, match="callable"):
        dm.docking_map(None, {"gain": [0.1]}, {"K": K}, progress=False)
    with pytest.raises(ValueError, match="axes"):
        dm.docking_map(first_order, {}, {"K": K}, progress=False)
    with pytest.raises(ValueError, match="axis 'gain'"):
        dm.docking_map(first_order, {"gain": [np.nan], "pole": [5.0]}, {"K": K}, progress=False)
    with pytest.raises(ValueError, match="controllers"):
        dm.docking_map(first_order, {"gain": [0.1], "pole": [5.0]}, {}, progress=False)
    with pytest.raises(TypeError, match="discrete"):
        dm.docking_map(first_order, {"gain": [0.1], "pole": [5.0]}, {"K": control.ss([], [], [], [[1.0]])},
                       progress=False)
    with pytest.raises(ValueError, match="one rate"):
        dm.docking_map(first_order, {"gain": [0.1], "pole": [5.0]},
                       {"K": K, "K2": control.ss([[0.5]], [[0.0]], [[0.0]], [[1.0]], 2 * DT)}, progress=False)
    with pytest.raises(TypeError, match="DockedPoint"):
        dm.evaluate_point({"gain": 0.1}, lambda gain: "not a plant", {"K": K})
    with pytest.raises(SweepError, match="gain=0.1"):      # a failing point is named
        dm.docking_map(lambda gain: "not a plant", {"gain": [0.1]}, {"K": K}, n_jobs=1, progress=False)
    with pytest.raises(ValueError, match="omega"):
        dm.evaluate_point({"gain": 0.1, "pole": 5.0}, first_order, {"K": K}, omega=[1.0])
    pt = first_order(0.5, 5.0)
    with pytest.raises(ValueError, match="gains"):
        dm.gain_locus(pt.plant, K, 5.0, [0.5, 1.0])
    with pytest.raises(ValueError, match="computation_delay"):
        dm.gain_locus(pt.plant, K, 5.0, computation_delay=False)
    with pytest.raises(ValueError, match="mode_frequency"):
        dm.gain_locus(pt.plant, K, -1.0)
    M = dm.docking_map(first_order, {"gain": [0.1], "pole": [5.0]}, {"K": K}, n_jobs=1, progress=False)
    with pytest.raises(KeyError, match="unknown controller"):
        M.fraction_unstable("nope")
    with pytest.raises(ValueError, match="mask"):
        M.fraction_unstable("K", [True, False])
    with pytest.raises(ValueError, match="quantity"):
        M.grid("K", "poles")
