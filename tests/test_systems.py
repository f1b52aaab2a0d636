"""Tests of cfs_support.systems (generic state-space utilities).

References: hand-built matrices, numpy's SVD, the frequency response of the
full system (a sub-system's response is the corresponding block), and the
matrix exponential of the augmented ``[[A, B], [0, 0]] T`` for the ZOH.
"""
import numpy as np
import pytest
import scipy.linalg as sla
import control

from cfs_support.lft import frd
from cfs_support.systems import channel_indices, discretize, make_ss, norm2, ss_matrices, subsystem

from _plants import flex_plant


def test_ss_matrices_and_make_ss_round_trip_with_empty_dimensions():
    G = flex_plant(3, accel=True)
    A, B, C, D = ss_matrices(G)
    assert A.shape == (6, 6) and B.shape == (6, 3) and C.shape == (3, 6) and D.shape == (3, 3)
    H = make_ss(A, B, C, D, 0, inputs=["a", "b", "c"])
    assert all(np.array_equal(x, y) for x, y in zip(ss_matrices(H), (A, B, C, D)))
    assert list(H.input_labels) == ["a", "b", "c"]
    S = make_ss([], [], [], 2.0 * np.eye(2), 0.01)        # static gain, discrete
    assert (S.nstates, S.ninputs, S.noutputs, S.dt) == (0, 2, 2, 0.01)
    A0, B0, C0, D0 = ss_matrices(S)
    assert A0.shape == (0, 0) and B0.shape == (0, 2) and C0.shape == (2, 0)
    assert np.array_equal(D0, 2.0 * np.eye(2))


def test_norm2_is_the_largest_singular_value():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(4, 3, 5)) + 1j * rng.normal(size=(4, 3, 5))
    sv = np.linalg.svd(X, compute_uv=False)[:, 0]
    assert np.allclose(norm2(X), sv, rtol=1e-14)
    assert norm2(X[0]) == pytest.approx(sv[0], rel=1e-14)
    assert norm2(np.zeros((0, 3))) == 0.0
    assert np.array_equal(norm2(np.zeros((4, 0, 3))), np.zeros(4))


def test_channel_indices():
    assert np.array_equal(channel_indices([2, 0], 3), [2, 0])
    assert np.array_equal(channel_indices(1, 3), [1])
    with pytest.raises(ValueError, match=r"out of range: the system has 3 inputs"):
        channel_indices([3], 3, "port.inputs", "inputs")
    with pytest.raises(ValueError, match="integer channel indices"):
        channel_indices([0.5], 3)


def test_subsystem_is_the_block_of_the_transfer_matrix():
    G = flex_plant(3, accel=True)
    w = np.linspace(1.0, 20.0, 50)
    outs, ins = [2, 0], [1, 2]
    S = subsystem(G, outs, ins)
    assert S.nstates == G.nstates and S.dt == G.dt
    assert np.allclose(frd(S, w), frd(G, w)[:, outs][:, :, ins], rtol=1e-13, atol=0)
    # the hand slicing it replaces (notebook 07), bit for bit
    hand = control.StateSpace(G.A, G.B, G.C[outs], G.D[outs])
    R = subsystem(G, outs)
    assert all(np.array_equal(x, y) for x, y in zip(ss_matrices(R), ss_matrices(hand)))
    assert list(R.output_labels) == [G.output_labels[k] for k in outs]
    assert list(subsystem(G, inputs=[0]).input_labels) == [G.input_labels[0]]
    with pytest.raises(ValueError, match="out of range"):
        subsystem(G, [3])
    with pytest.raises(ValueError, match="at least one"):
        subsystem(G, [])
    with pytest.raises(TypeError, match="StateSpace"):
        subsystem(np.eye(2), [0])


def test_discretize_is_the_exact_zero_order_hold():
    G = flex_plant(2)
    fs = 50.0
    Gd = discretize(G, fs)
    A, B, C, D = ss_matrices(G)
    n, m = B.shape
    E = sla.expm(np.block([[A, B], [np.zeros((m, n + m))]]) / fs)
    assert Gd.dt == pytest.approx(1 / fs, rel=0)
    scale = np.linalg.norm(E, 2)
    assert np.max(np.abs(Gd.A - E[:n, :n])) < 1e-13 * scale
    assert np.max(np.abs(Gd.B - E[:n, n:])) < 1e-13 * scale
    assert np.array_equal(Gd.C, C) and np.array_equal(Gd.D, D)
    # first-order hold: same A, and the DC gain is kept (a hold reproduces constants)
    Gf = discretize(G, fs, hold="foh")
    assert np.allclose(Gf.A, Gd.A, rtol=0, atol=1e-14)
    assert np.allclose(Gf.dcgain(), G.dcgain(), rtol=1e-9)


def test_discretize_bad_input():
    G = flex_plant(2)
    with pytest.raises(ValueError, match="hold"):
        discretize(G, hold="tustin")
    with pytest.raises(ValueError, match="fs"):
        discretize(G, 0.0)
    with pytest.raises(ValueError, match="continuous-time"):
        discretize(control.sample_system(G, 0.01))
    with pytest.raises(TypeError, match="StateSpace"):
        discretize(np.eye(2))
    with pytest.raises(ValueError, match="NaN or inf"):
        discretize(control.StateSpace([[np.nan]], [[1.0]], [[1.0]], [[0.0]]))


def test_gain_at_is_the_largest_singular_value():
    from cfs_support.systems import gain_at

    # G(s) = diag(1/(s+1), 2/(s+2)): at s = 0 the gains are 1 and 1, at s = 1j*2 they are 1/sqrt(5), 2/sqrt(8)
    G = control.ss(np.diag([-1.0, -2.0]), np.diag([1.0, 2.0]), np.eye(2), np.zeros((2, 2)))
    assert gain_at(G, 0.0) == pytest.approx(1.0, rel=1e-14)
    assert gain_at(G, 2j) == pytest.approx(max(1 / np.sqrt(5), 2 / np.sqrt(8)), rel=1e-14)
    # a discrete integrator-free system: z = 1 is DC, z = -1 the Nyquist frequency
    Gd = control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 0.01)
    assert gain_at(Gd, 1.0) == pytest.approx(2.0, rel=1e-14)
    assert gain_at(Gd, -1.0) == pytest.approx(1 / 1.5, rel=1e-14)
    with pytest.raises(TypeError):
        gain_at(np.eye(2), 0.0)
    with pytest.raises(ValueError, match="finite"):
        gain_at(G, np.nan)


def test_smallest_poles_are_nearest_the_origin():
    from cfs_support.systems import smallest_poles

    G = control.ss(np.diag([-5.0, -0.1, -2.0, 3.0]), np.ones((4, 1)), np.ones((1, 4)), 0.0)
    assert np.allclose(smallest_poles(G, 2), [-0.1, -2.0])
    assert np.allclose(smallest_poles(G, 4), [-0.1, -2.0, 3.0, -5.0])
    with pytest.raises(ValueError, match="1..4"):
        smallest_poles(G, 5)
    with pytest.raises(TypeError):
        smallest_poles(np.eye(2), 1)
