"""Tests of cfs_support.sampled_modal: exact-hold modal fits with relative errors (thesis 5.1, 5.5)."""
import numpy as np
import pytest
from scipy.linalg import eigh

import control

from cfs_support import assembly as asm
from cfs_support import sampled_modal as sm
from cfs_support.experiment import exact_frf

FS_HOLD = 10.0                                   # Hz: Nyquist 31.4 rad/s


W_HOLD = np.geomspace(0.5, 25.0, 200)


def suspended_chain(k_local=80.0, m_local=0.02, beta=0.008):
    """Three masses on a soft suspension (a mode below the band), a flexible
    mode in the band and a stiff local mode (above the Nyquist frequency for
    the default k_local); Rayleigh damping, so real modes are exact.  Forces
    at masses 1-2, accelerations at all three."""
    M = np.diag([0.5, 0.3, m_local])
    K = np.array([[0.002 + 2.0, -2.0, 0.0], [-2.0, 2.0 + k_local, -k_local], [0.0, -k_local, k_local]])
    sys = asm.mdk_statespace(M, 0.02 * M + beta * K, K, force_map=np.eye(3)[:, :2], outputs=("acceleration",))
    w = np.sqrt(eigh(K, M, eigvals_only=True))
    return sys, w, (0.02 / w + beta * w) / 2


def noisy(H, level, seed):
    rng = np.random.default_rng(seed)
    return H * (1 + level * (rng.standard_normal(H.shape) + 1j * rng.standard_normal(H.shape)) / np.sqrt(2))


def test_fit_sampled_modal_recovers_the_continuous_structure():
    """Sampled data with 0.1 % noise: the suspension, the flexible mode and the
    local mode above the Nyquist frequency are found, the fit is at the noise
    level, the *continuous* model matches the structure (the hold is removed
    exactly) and the colocated port residues are positive (passive)."""
    sys, wt, zt = suspended_chain()
    H = noisy(exact_frf(sys, W_HOLD, fs=FS_HOLD), 1e-3, 0)
    m = sm.fit_sampled_modal_auto(W_HOLD, H, 1, n_below=1, n_above=1, hold_fs=FS_HOLD)
    assert m.f[1] == pytest.approx(wt[1], rel=1e-4) and m.zeta[1] == pytest.approx(zt[1], rel=1e-2)
    # outside the band only the in-band effect of a mode is seen: the classes are kept, the values are loose
    assert m.f[0] == pytest.approx(wt[0], rel=0.2) and m.f[2] > W_HOLD[-1]
    assert m.info["cost"] < 1.5 * 1e-3 ** 2 / 2 and m.info["n_refits"] == 0
    assert np.all(m.residual == 0)
    Hc = exact_frf(sys, W_HOLD)
    assert np.max(np.abs(m.frd(W_HOLD) - Hc) / np.abs(Hc)) < 0.01
    assert np.all(m.c[:2] * m.b.T > 0)                       # colocated residues (forces at masses 1, 2)
    # explicit starts and bounds give the same model
    m2 = sm.fit_sampled_modal(W_HOLD, H, [0.1, 3.0, 60.0], [0.1, 0.05, 0.1], hold_fs=FS_HOLD,
                              freq_bounds=[(0.005, 0.5), (0.5, 25.0), (25.0, 2500.0)])
    assert m2.f[:2] == pytest.approx(m.f[:2], rel=1e-3) and m2.info["cost"] == pytest.approx(m.info["cost"], rel=0.01)
    # a constant residual is an option (and fits as well)
    m3 = sm.fit_sampled_modal(W_HOLD, H, m.f, m.zeta, hold_fs=FS_HOLD, residual=True)
    assert m3.info["cost"] <= 1.01 * m.info["cost"] and np.any(m3.residual != 0)
    with pytest.raises(ValueError, match="equal-length positive"):
        sm.fit_sampled_modal(W_HOLD, H, [1.0, 2.0], [0.1], hold_fs=FS_HOLD)
    with pytest.raises(ValueError, match="outside their bounds"):
        sm.fit_sampled_modal(W_HOLD, H, [1.0], [0.1], freq_bounds=[(2.0, 3.0)])
    with pytest.raises(ValueError, match="no non-zero channel"):
        sm.fit_sampled_modal(W_HOLD, np.zeros_like(H), [1.0], [0.1])
    with pytest.raises(ValueError, match="damping bounds"):
        sm.fit_sampled_modal(W_HOLD, H, [1.0], [0.1], zeta_bounds=(0.1, 1.0))
    with pytest.raises(ValueError, match="als_iterations must be a positive integer"):
        sm.fit_sampled_modal(W_HOLD, H, [1.0], [0.1], als_iterations=0)


def test_fit_sampled_modal_auto_adds_a_mode_without_peak():
    """A heavily damped in-band mode makes no peak: it is added where the fit
    misses most and found; bad arguments are refused."""
    sys, wt, zt = suspended_chain(k_local=2.0, m_local=0.01, beta=0.04)
    H = noisy(exact_frf(sys, W_HOLD, fs=FS_HOLD), 1e-3, 1)
    m = sm.fit_sampled_modal_auto(W_HOLD, H, 2, n_below=1, hold_fs=FS_HOLD)
    assert m.info["n_refits"] == 1
    assert m.f[1:] == pytest.approx(wt[1:], rel=1e-3) and m.zeta[1:] == pytest.approx(zt[1:], rel=1e-2)
    with pytest.raises(ValueError, match="non-negative integer"):
        sm.fit_sampled_modal_auto(W_HOLD, H, -1)
    with pytest.raises(ValueError, match="no modes requested"):
        sm.fit_sampled_modal_auto(W_HOLD, H, 0, n_below=0)
    with pytest.raises(ValueError, match="sets the frequency bounds"):
        sm.fit_sampled_modal_auto(W_HOLD, H, 1, freq_bounds=0.1)
    with pytest.raises(ValueError, match="0 < lo < hi"):
        sm.fit_sampled_modal_auto(W_HOLD, H, 1, band=(0.0, 10.0))


def test_fit_sampled_modal_groups_joins_decoupled_directions():
    """Two decoupled chains (like Str2's two directions) and a sensor that sees
    both (cross-axis): one model, each group's modes driven only by its own
    inputs, every channel fitted (the cross sensor included)."""
    sa, wa, _ = suspended_chain()
    sb, wb, _ = suspended_chain(k_local=150.0, m_local=0.03)
    sys = control.append(sa, sb)
    cross = np.zeros((1, sys.noutputs))
    cross[0, 0], cross[0, 3] = 1.0, 0.05                    # mass 1 of A with 5 % of mass 1 of B
    sys = control.ss(sys.A, sys.B, np.vstack([sys.C, cross @ sys.C]), np.vstack([sys.D, cross @ sys.D]))
    H = noisy(exact_frf(sys, W_HOLD, fs=FS_HOLD), 1e-3, 2)
    m = sm.fit_sampled_modal_groups(W_HOLD, H, [([0, 1], 1, 1, 1), ([2, 3], 1, 1, 1)], hold_fs=FS_HOLD)
    ga, gb = m.info["groups"]
    assert ga["inputs"] == [0, 1] and gb["modes"] == [3, 4, 5]
    assert m.f[ga["modes"]][1] == pytest.approx(wa[1], rel=1e-4)
    assert m.f[gb["modes"]][1] == pytest.approx(wb[1], rel=1e-4)
    assert np.all(m.f[ga["modes"] + gb["modes"]][[2, 5]] > W_HOLD[-1])
    assert np.all(m.b[ga["modes"]][:, 2:] == 0) and np.all(m.b[gb["modes"]][:, :2] == 0)
    assert max(ga["cost"], gb["cost"]) < 1.5 * 1e-3 ** 2 / 2
    T = exact_frf(m.to_statespace(), W_HOLD, fs=FS_HOLD)
    assert np.max(np.abs(T[:, 6, 2] - H[:, 6, 2]) / np.abs(H[:, 6, 2])) < 0.01     # the cross channel
    # the continuous structure (up to 15 rad/s: near the top of the band B's local mode above the Nyquist
    # frequency is not resolved - several poles fit the sampled data at the noise level)
    lo = W_HOLD <= 15.0
    Hc = exact_frf(sys, W_HOLD[lo])
    peak = np.max(np.abs(Hc), axis=0)
    nz = peak > 1e-9 * np.max(peak)
    assert np.max((np.max(np.abs(m.frd(W_HOLD[lo]) - Hc), axis=0) / np.where(nz, peak, 1))[nz]) < 0.01
    assert np.max(np.abs(m.frd(W_HOLD)[:, ~nz])) == 0                                # uncoupled channels stay empty
    with pytest.raises(ValueError, match="each in one group only"):
        sm.fit_sampled_modal_groups(W_HOLD, H, [([0, 1], 1, 1, 1), ([1, 2], 1, 1, 1)])
    with pytest.raises(ValueError, match=r"must be \(inputs, n_in_band"):
        sm.fit_sampled_modal_groups(W_HOLD, H, [([0, 1], 1)])
    with pytest.raises(ValueError, match="groups is empty"):
        sm.fit_sampled_modal_groups(W_HOLD, H, [])
