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
