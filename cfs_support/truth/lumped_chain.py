"""A peer-style MIMO modal test on two lumped chains joined by a weak spring (truth side).

This is a *truth simulator*: it knows the "real" structure and produces the
data an experimenter would measure on it, for testing identification on data
that are not the Caltech Flexible Structure's (issue 16).  Estimation code
must never import it (the hard wall of :mod:`cfs_support.truth`); it imports
nothing from the package except :mod:`cfs_support.validation`.

Structure
---------
Two identical fixed-free chains of ``n`` equal masses ``m`` and springs ``k``
(ground - k - m - k - m - ... - m) whose tip masses are joined by a weak
coupling spring ``k_c``.  Each mode of one chain splits into an in-phase and
an out-of-phase mode of the pair, a *close pair*.  The damping is modal
(classical), so the structure is exactly the modal model of thesis eq. 3.1
(receptance form, ``n(w) = 1``):

.. math::

    H(\\omega) = \\sum_m \\frac{\\phi_{\\rm out}^{(m)} \\phi_{\\rm in}^{(m)T}}
                             {\\omega_m^2 - \\omega^2 + 2\\sqrt{-1}\\zeta_m\\omega_m\\omega}

with mass-normalised mode shapes ``phi``.

Pair separation
---------------
The separation of a pair ``(a, b)`` is measured in units of its half-power
bandwidth, ``s = |w_b - w_a| / (2 zeta_bar w_bar)`` (``zeta_bar``, ``w_bar``
the pair's means).  ``k_c`` is chosen so that the closest pair has the
requested ``separation`` (default 0.05: modal overlap 20); the other pairs are
further apart.

Measurement (the peer project's published protocol, issue 16)
-------------------------------------------------------------
* periodic random excitation: ``n_realizations`` independent random-phase,
  flat-amplitude multisines per input over the band, each applied until the
  response is in steady state, one period of each recorded;
* force sensors at the 2 inputs and displacement sensors at ``n_out`` = 6
  DOFs; white Gaussian noise of ``noise`` (2 %) of each signal's RMS on every
  measured time signal (forces and responses);
* the multiple-input H1 estimate ``H1 = G_yu G_uu^{-1}`` per frequency line,
  ``G_yu = sum_r Y_r U_r^H``, ``G_uu = sum_r U_r U_r^H`` (receptance).

The force is a multisine, i.e. a band-limited continuous-time signal, so the
sampled steady-state response is exact: ``y(t_k) = sum_l H(w_l) U_l
exp(j w_l t_k)`` on the excited lines (no hold, no leakage, no aliasing).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
from scipy.optimize import brentq

from ..validation import as_frequency_grid, as_rng

__all__ = ["ChainPair", "ChainModalTest", "chain_pair", "chain_modal_test", "pair_separations"]


@dataclass
class ChainPair:
    """Two lumped chains joined by a weak spring: matrices and exact modal data.

    Attributes
    ----------
    M, K, C : (N, N) arrays
        Mass, stiffness and (modal) damping matrices, ``N = 2 n``; DOFs
        ``0..n-1`` are chain A (base to tip), ``n..2n-1`` chain B.
    k_coupling : float
        Stiffness of the spring between the two tip masses.
    inputs, outputs : list of int
        DOFs of the force inputs and of the displacement outputs.
    f : (N,) array
        Natural frequencies in rad/s, increasing.
    zeta : (N,) array
        Modal damping ratios.
    shapes : (N, N) array
        Mass-normalised mode shapes (columns), sign fixed so that the largest
        entry is positive.
    """

    M: np.ndarray
    K: np.ndarray
    C: np.ndarray
    k_coupling: float
    inputs: list
    outputs: list
    f: np.ndarray
    zeta: np.ndarray
    shapes: np.ndarray

    @property
    def c(self) -> np.ndarray:
        """True output weights ``c`` (ny, M): mode shapes at the outputs."""
        return self.shapes[self.outputs, :]

    @property
    def b(self) -> np.ndarray:
        """True input weights ``b`` (M, nu): participation factors at the inputs."""
        return self.shapes[self.inputs, :].T

    def frf(self, omega: np.ndarray) -> np.ndarray:
        """Exact receptance ``(K - w^2 M + j w C)^{-1}`` at outputs x inputs, shape (nf, ny, nu)."""
        w = as_frequency_grid(omega)
        out = np.empty((w.size, len(self.outputs), len(self.inputs)), complex)
        E = np.zeros((self.M.shape[0], len(self.inputs)))
        E[self.inputs, np.arange(len(self.inputs))] = 1.0
        for k, wk in enumerate(w):
            X = np.linalg.solve(self.K - wk**2 * self.M + 1j * wk * self.C, E)
            out[k] = X[self.outputs, :]
        return out

    def modal_frf(self, omega: np.ndarray) -> np.ndarray:
        """The same receptance from the modal sum (eq. 3.1 with ``n(w) = 1``)."""
        w = as_frequency_grid(omega)[:, None]
        den = self.f[None, :] ** 2 - w**2 + 2j * self.zeta[None, :] * self.f[None, :] * w
        return np.einsum("im,km,mj->kij", self.c, 1.0 / den, self.b)


def _chain_matrices(n, mass, stiffness, k_coupling):
    N = 2 * n
    M = mass * np.eye(N)
    K = np.zeros((N, N))
    for chain in range(2):
        o = chain * n
        for i in range(n):
            K[o + i, o + i] += stiffness                     # spring below mass i
            if i + 1 < n:
                K[o + i, o + i] += stiffness                 # spring above mass i
                K[o + i, o + i + 1] -= stiffness
                K[o + i + 1, o + i] -= stiffness
    a, b = n - 1, 2 * n - 1
    K[a, a] += k_coupling
    K[b, b] += k_coupling
    K[a, b] -= k_coupling
    K[b, a] -= k_coupling
    return M, K


def _modes(M, K):
    lam, V = sla.eigh(K, M)
    V = V * np.where(V[np.argmax(np.abs(V), axis=0), np.arange(V.shape[1])] < 0, -1.0, 1.0)
    return np.sqrt(lam), V


def pair_separations(f: np.ndarray, zeta: np.ndarray) -> np.ndarray:
    """Separations of consecutive pairs ``(0, 1), (2, 3), ...`` in half-power bandwidths.

    ``s = |f_b - f_a| / (2 zeta_bar f_bar)`` with the pair's mean damping and frequency.
    """
    f = np.asarray(f, float)
    z = np.asarray(zeta, float)
    if f.size % 2 or z.shape != f.shape:
        raise ValueError(f"f and zeta must have the same even length, got {f.shape} and {z.shape}")
    fa, fb, za, zb = f[0::2], f[1::2], z[0::2], z[1::2]
    return np.abs(fb - fa) / ((za + zb) * (fa + fb) / 2)


def _check_positive(value, name):
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be a number, got {type(value).__name__}") from exc
    if not (np.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be positive and finite, got {value!r}")
    return v


def chain_pair(n_masses: int = 3, *, mass: float = 1.0, stiffness: float = 5000.0,
               zeta: float | np.ndarray = (0.010, 0.012, 0.015), separation: float = 0.05,
               inputs: tuple = (0, 4), outputs: tuple | None = None) -> ChainPair:
    """Two fixed-free chains joined at their tips by a spring giving the requested pair separation.

    Parameters
    ----------
    n_masses : int
        Masses per chain (the structure has ``2 n`` modes in ``n`` close pairs).
    mass, stiffness : float
        Every mass (kg) and chain spring (N/m).  The defaults put the pairs
        near 5.0, 14.0 and 20.3 Hz.
    zeta : float or array_like
        Modal damping: a scalar, one value per pair (length ``n``, both
        members of a pair share it) or one per mode (length ``2 n``).
    separation : float
        Separation of the closest pair in half-power bandwidths
        (:func:`pair_separations`); in (0, 2].
    inputs, outputs : sequence of int
        Force-input DOFs and displacement-output DOFs (default: all ``2 n``).

    Returns
    -------
    ChainPair
    """
    if isinstance(n_masses, bool) or not isinstance(n_masses, (int, np.integer)) or n_masses < 1:
        raise ValueError(f"n_masses must be a positive integer, got {n_masses!r}")
    n = int(n_masses)
    N = 2 * n
    mass = _check_positive(mass, "mass")
    stiffness = _check_positive(stiffness, "stiffness")
    sep = _check_positive(separation, "separation")
    if sep > 2:
        raise ValueError(f"separation must be at most 2 bandwidths (a weak coupling), got {sep}")
    z = np.atleast_1d(np.asarray(zeta, float))
    if z.size == 1:
        z = np.full(N, z[0])
    elif z.size == n:
        z = np.repeat(z, 2)
    elif z.size != N:
        raise ValueError(f"zeta must be a scalar, {n} values (one per pair) or {N} (one per mode), got {z.size}")
    if not np.all((z > 0) & (z < 1)):
        raise ValueError(f"damping ratios must lie in (0, 1), got {z}")
    idx_in = [int(i) for i in inputs]
    idx_out = list(range(N)) if outputs is None else [int(i) for i in outputs]
    for name, idx in (("input", idx_in), ("output", idx_out)):
        if not idx or any(i < 0 or i >= N for i in idx) or len(set(idx)) != len(idx):
            raise ValueError(f"{name} DOFs must be distinct indices in 0..{N - 1}, got {idx}")

    def min_sep(log_kc):
        _, Kc = _chain_matrices(n, mass, stiffness, np.exp(log_kc))
        fm, _ = _modes(np.eye(N) * mass, Kc)
        return float(np.min(pair_separations(fm, z))) - sep

    # the weakest coupling that reaches the separation: first sign change on a log grid, then brentq
    grid = np.log(stiffness) + np.linspace(np.log(1e-9), 0.0, 181)
    vals = np.array([min_sep(g) for g in grid])
    up = np.flatnonzero((vals[:-1] < 0) & (vals[1:] >= 0))
    if vals[0] >= 0 or up.size == 0:
        raise ValueError(f"separation {sep} cannot be reached with a coupling weaker than the chain springs")
    kc = float(np.exp(brentq(min_sep, grid[up[0]], grid[up[0] + 1], xtol=1e-14, rtol=1e-14)))
    M, K = _chain_matrices(n, mass, stiffness, kc)
    f, V = _modes(M, K)
    C = M @ V @ np.diag(2 * z * f) @ V.T @ M
    return ChainPair(M=M, K=K, C=C, k_coupling=kc, inputs=idx_in, outputs=idx_out, f=f, zeta=z, shapes=V)


@dataclass
class ChainModalTest:
    """Simulated MIMO modal test of a :class:`ChainPair` (receptance, rad/s).

    Attributes
    ----------
    omega : (nf,) array
        Excited frequency lines, rad/s.
    H : (nf, ny, nu) array
        Multiple-input H1 estimate (displacement / force).
    H_exact : (nf, ny, nu) array
        Exact receptance on the same lines.
    system : ChainPair
        The structure, with the true modal parameters (``f``, ``zeta``,
        ``c``, ``b``).
    form : str
        ``'receptance'``.
    input_names, output_names : list of str
    noise_floor : float
        Expected cost ``sum |H1 - H|^2`` of the true model on these data,
        estimated from the spread of the realisations.
    info : dict
        Protocol (sampling rate, period, realisations, noise level, seed).
    """

    omega: np.ndarray
    H: np.ndarray
    H_exact: np.ndarray
    system: ChainPair
    form: str
    input_names: list
    output_names: list
    noise_floor: float
    info: dict = field(default_factory=dict)


def chain_modal_test(seed: int | np.random.Generator | None = 0, *, noise: float = 0.02,
                     separation: float = 0.05, n_realizations: int = 16, fs: float = 64.0,
                     period: float = 50.0, band_hz: tuple = (2.0, 25.0),
                     system: ChainPair | None = None) -> ChainModalTest:
    """Peer-style periodic-random MIMO modal test with multiple-input H1 estimation.

    Parameters
    ----------
    seed : int or numpy.random.Generator, optional
        Seeds the random phases and the noise (``None``: seed 0).
    noise : float
        Standard deviation of the white noise on each measured time signal,
        as a fraction of that signal's RMS (default 2 %).
    separation : float
        Closest-pair separation in half-power bandwidths (:func:`chain_pair`).
    n_realizations : int
        Independent multisine realisations per input channel pair (at least
        the number of inputs, so that ``G_uu`` is invertible).
    fs : float
        Sampling rate, Hz.
    period : float
        Period of the multisine = record length, s (line spacing ``1/period`` Hz).
    band_hz : (float, float)
        Excited band, Hz.
    system : ChainPair, optional
        Structure to test (default ``chain_pair(separation=separation)``).

    Returns
    -------
    ChainModalTest
    """
    rng = as_rng(seed)
    noise = float(noise)
    if not (np.isfinite(noise) and noise >= 0):
        raise ValueError(f"noise must be a non-negative fraction of the signal RMS, got {noise!r}")
    fs = _check_positive(fs, "fs")
    period = _check_positive(period, "period")
    n_samp = int(round(fs * period))
    if abs(n_samp - fs * period) > 1e-9 * n_samp:
        raise ValueError(f"fs * period must be an integer number of samples, got {fs * period}")
    lo, hi = (float(v) for v in band_hz)
    if not (0 < lo < hi < fs / 2):
        raise ValueError(f"band_hz must satisfy 0 < low < high < fs/2 = {fs / 2}, got {band_hz}")
    sysm = chain_pair(separation=separation) if system is None else system
    if not isinstance(sysm, ChainPair):
        raise TypeError(f"system must be a ChainPair, got {type(sysm).__name__}")
    nu, ny = len(sysm.inputs), len(sysm.outputs)
    if isinstance(n_realizations, bool) or not isinstance(n_realizations, (int, np.integer)) \
            or n_realizations < nu:
        raise ValueError(f"n_realizations must be an integer >= the number of inputs ({nu}), got {n_realizations!r}")
    freqs = np.fft.rfftfreq(n_samp, 1 / fs)
    lines = np.flatnonzero((freqs >= lo) & (freqs <= hi))
    w = 2 * np.pi * freqs[lines]
    H0 = sysm.frf(w)
    Gyu = np.zeros((lines.size, ny, nu), complex)
    Guu = np.zeros((lines.size, nu, nu), complex)
    Hr = []
    for _ in range(int(n_realizations)):
        spec_u = np.zeros((freqs.size, nu), complex)
        spec_u[lines] = np.exp(2j * np.pi * rng.random((lines.size, nu)))
        u = np.fft.irfft(spec_u, n=n_samp, axis=0)
        spec_u *= 1.0 / np.sqrt(np.mean(u**2, axis=0))[None, :]      # unit-RMS forces
        u = np.fft.irfft(spec_u, n=n_samp, axis=0)
        spec_y = np.zeros((freqs.size, ny), complex)
        spec_y[lines] = np.einsum("kij,kj->ki", H0, spec_u[lines])   # exact periodic steady state
        y = np.fft.irfft(spec_y, n=n_samp, axis=0)
        u_m = u + noise * np.sqrt(np.mean(u**2, axis=0)) * rng.standard_normal(u.shape)
        y_m = y + noise * np.sqrt(np.mean(y**2, axis=0)) * rng.standard_normal(y.shape)
        U = np.fft.rfft(u_m, axis=0)[lines]
        Y = np.fft.rfft(y_m, axis=0)[lines]
        Gyu += np.einsum("ki,kj->kij", Y, U.conj())
        Guu += np.einsum("ki,kj->kij", U, U.conj())
        Hr.append((Y, U))
    H1 = np.linalg.solve(Guu.transpose(0, 2, 1), Gyu.transpose(0, 2, 1)).transpose(0, 2, 1)
    # noise floor: residuals of the realisations about the H1 fit, sum_r |Y_r - H1 U_r|^2 scaled
    resid = sum(np.sum(np.abs(Y - np.einsum("kij,kj->ki", H1, U)) ** 2, axis=1) for Y, U in Hr)
    dof = int(n_realizations) - nu
    if dof > 0:
        s2 = resid / dof                                        # per-line output-noise variance
        inv = np.linalg.inv(Guu)
        floor = float(np.sum(s2 * np.real(np.trace(inv, axis1=1, axis2=2))))
    else:
        floor = float("nan")
    return ChainModalTest(
        omega=w, H=H1, H_exact=H0, system=sysm, form="receptance",
        input_names=[f"F{i}" for i in sysm.inputs], output_names=[f"x{i}" for i in sysm.outputs],
        noise_floor=floor,
        info={"fs": fs, "period": period, "n_realizations": int(n_realizations), "noise": noise,
              "band_hz": (lo, hi), "separations": pair_separations(sysm.f, sysm.zeta).tolist(),
              "k_coupling": sysm.k_coupling},
    )

