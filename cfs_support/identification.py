"""MIMO modal identification of the Caltech Flexible Structure (thesis Chapter 3, 5.3).

Two fitting engines share one API and one result object
(:class:`IdentificationResult`):

* :func:`fit_thesis` -- the thesis's algorithm of 3.2, implemented as
  written: the channel errors ``f_ij`` (eq. 3.5) are driven to zero together
  by a vector Newton step with the Moore-Penrose pseudo-inverse
  (eqs. 3.8-3.9) and a vector steepest-descent step (eq. 3.12), each followed
  by a line minimisation of ``||F||_1``, alternating two Newton steps with one
  steepest-descent step; frequencies outside their bounds are reset to the
  initial estimate and dampings are clipped to their limits (3.2.4).
  :func:`fit_staged` runs the staged procedure of 3.5.2 (SIMO, restricted
  MIMO, full MIMO) with either engine.
* :func:`fit_modal` -- our recommended method: variable projection on the
  poles (frequencies and dampings; weights and residual eliminated by linear
  least squares), then a trust-region Levenberg-Marquardt polish
  (:func:`scipy.optimize.least_squares`) of all parameters of the rank-one
  modal model on the stacked real and imaginary errors of all channels, with
  analytic Jacobians.  Its cost, ``sum_ij f_ij``, is the thesis's own scalar
  error ``||F||_1``.

Initial estimates are automatic (:func:`initial_estimates`): a least-squares
complex-frequency (LSCF) common-denominator fit over a range of model orders
with a stabilisation check, ranking of the stable poles by their modal
contribution, linear least squares for the residue matrices and a rank-one
(SVD) split of each residue into output weights ``c`` and input weights
``b``; peak picking on the RMS sum over channels (:func:`peak_pick`) fills in
if too few stable poles are found.

:func:`identify_modal_weights` is the partial identification of 5.3.3: the
modal weights ``alpha^(m)`` are fitted so that the mass-modified LFT of
Fig. 5.1 (:func:`attach_mass_frd`) reproduces measured data of the
structure with a known mass attached.

:func:`thesis_benchmarks` / :func:`benchmark_problem` hold the benchmark
problems of 3.3 (Tables 3.1, 3.2) with the thesis's values.
"""
from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
from scipy.optimize import least_squares
from tqdm import tqdm

from .validation import as_finite_matrix, as_frd_array, as_frequency_grid
from .modal import FORMS, ModalModel, modal_factor

__all__ = [
    "IdentificationResult",
    "ModalWeightResult",
    "channel_errors",
    "total_error",
    "rms_response",
    "assemble_simo",
    "peak_pick",
    "refine_resonance_grid",
    "lscf_poles",
    "initial_estimates",
    "fit_residues",
    "fit_thesis",
    "fit_modal",
    "fit_staged",
    "attachment_weights",
    "attach_mass_frd",
    "run_benchmark",
    "identify_modal_weights",
    "thesis_benchmarks",
    "benchmark_problem",
    "zoh_factor",
    "sampled_frd",
]


# ============================================================== validation
def _check_data(omega, H, shape=None, name="H"):
    w = as_frequency_grid(omega)
    A = as_frd_array(H, nf=w.size, name=name, shape=shape)
    return w, A


def _check_zeta_bounds(zeta_bounds):
    try:
        lo, hi = (float(v) for v in zeta_bounds)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"zeta_bounds must be a pair (low, high), got {zeta_bounds!r}") from exc
    if not (0.0 < lo < hi < 1.0):
        raise ValueError(
            f"damping bounds must satisfy 0 < low < high < 1 (fractions of critical), got ({lo}, {hi})"
        )
    return lo, hi


def _check_n_modes(n_modes, nf, n_channels, n_unknowns=None):
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or n_modes < 1:
        raise ValueError(f"n_modes must be a positive integer, got {n_modes!r}")
    if 2 * n_modes + 1 > nf:
        raise ValueError(
            f"n_modes={n_modes} is more modes than the data can support: {n_modes} modes need at "
            f"least 2*M+1={2 * n_modes + 1} frequency points, the grid has {nf}"
        )
    if n_unknowns is not None and n_unknowns > 2 * nf * n_channels:
        raise ValueError(
            f"more modes than the data can support: {n_unknowns} unknown parameters but only "
            f"{2 * nf * n_channels} real data points (2 x {nf} frequencies x {n_channels} channels)"
        )


def _check_channel_weight(weight, ny, nu):
    if weight is None:
        return np.ones((ny, nu))
    W = as_finite_matrix(weight, name="weight", shape=(ny, nu)).astype(float)
    if np.any(W < 0) or not np.any(W > 0):
        raise ValueError("channel weights must be non-negative and not all zero")
    return W


# ======================================================= small utilities
def channel_errors(model, omega, H, hold_fs=None):
    """Channel errors ``f_ij = sum_k |T_ij(w_k) - gamma_ij(w_k)|^2`` (eqs. 3.3, 3.5).

    Parameters
    ----------
    model : ModalModel
    omega : (nf,) array
    H : (nf, ny, nu) array
        Measured FRF ``gamma_ij`` (eq. 3.2).
    hold_fs : float, optional
        Compare the data with the model as measured through a zero-order
        hold at this sampling rate (Hz), :func:`sampled_frd`.

    Returns
    -------
    F : (ny, nu) array
        ``F[i, j] = f_ij``; ``F.sum()`` is the scalar error ``||F||_1``.
    """
    w, A = _check_data(omega, H, shape=(model.ny, model.nu))
    E = sampled_frd(model, w, hold_fs) - A
    return np.sum(E.real**2 + E.imag**2, axis=0)


def total_error(model, omega, H, hold_fs=None):
    """Scalar error ``||F||_1 = sum_ij f_ij`` used by the thesis's line search (3.2.2)."""
    return float(channel_errors(model, omega, H, hold_fs=hold_fs).sum())


def rms_response(H):
    """RMS sum over channels at each frequency, ``sqrt(sum_ij |H_ij|^2)`` (Fig. 3.9).

    Parameters
    ----------
    H : (nf, ny, nu) array

    Returns
    -------
    (nf,) array
    """
    A = as_frd_array(H)
    return np.sqrt(np.sum(np.abs(A) ** 2, axis=(1, 2)))


def assemble_simo(simo_frfs, nf=None):
    """Assemble single-input experiments into one MIMO data set (3.1).

    Parameters
    ----------
    simo_frfs : sequence of arrays
        One FRF per input, each ``(nf, ny)`` or ``(nf, ny, 1)``.
    nf : int, optional
        Expected number of frequencies.

    Returns
    -------
    H : (nf, ny, nu) complex array
    """
    cols = []
    for j, Hj in enumerate(simo_frfs):
        A = np.asarray(Hj)
        if A.ndim == 2:
            A = A[:, :, None]
        A = as_frd_array(A, nf=nf, name=f"SIMO FRF {j}")
        if A.shape[2] != 1:
            raise ValueError(f"SIMO FRF {j} must have a single input column, got shape {A.shape}")
        if cols and A.shape[:2] != cols[0].shape[:2]:
            raise ValueError(
                f"SIMO FRF {j} has shape {A.shape[:2]} (nf, ny), the first has {cols[0].shape[:2]}"
            )
        cols.append(A)
    if not cols:
        raise ValueError("simo_frfs is empty")
    return np.concatenate(cols, axis=2)


def peak_pick(omega, H, n_peaks, zeta_max=0.2, prominence=0.35):
    """Peak picking on the RMS sum over channels (3.5.2 'plots of magnitude').

    Local maxima of :func:`rms_response` that stand out by at least
    ``prominence`` in natural-log amplitude (0.35 ~ 3 dB, the half-power
    level; :func:`scipy.signal.find_peaks`), ranked by height; the damping
    of each is estimated from the half-power bandwidth
    ``zeta = (w2 - w1) / (2 f)`` (clipped to ``[1e-4, zeta_max]``).

    Returns
    -------
    f, zeta : arrays of length <= n_peaks (sorted by frequency)
    """
    from scipy.signal import find_peaks

    w, A = _check_data(omega, H)
    r = rms_response(A)
    if w.size < 3 or not np.any(r > 0):
        return np.zeros(0), np.zeros(0)
    lr = np.log(np.maximum(r, np.max(r) * 1e-300))
    idx, _ = find_peaks(lr, prominence=prominence)
    idx = sorted(idx, key=lambda k: -r[k])[: int(n_peaks)]
    f, z = [], []
    for k in idx:
        lo, hi = _half_power_band(w, r, k)
        zeta = (w[hi] - w[lo]) / (2 * w[k])
        f.append(w[k])
        z.append(float(np.clip(zeta, 1e-4, zeta_max)))
    o = np.argsort(f)
    return np.asarray(f)[o], np.asarray(z)[o]


def _half_power_band(w, r, k):
    """Indices ``lo < k < hi`` of the first samples at or below half power around peak ``k``."""
    half = r[k] / np.sqrt(2)
    lo = k
    while lo > 0 and r[lo] > half:
        lo -= 1
    hi = k
    while hi < w.size - 1 and r[hi] > half:
        hi += 1
    return lo, hi


def refine_resonance_grid(measure, omega, n_peaks, *, points_per_bandwidth=8, bandwidths=4.0,
                          max_rounds=8, prominence=0.35, progress=False):
    """Stepped-sine zoom measurement: refine the grid around resonances until they are resolved.

    For lightly damped modes (``zeta ~ 1e-4``, Table 5.1) the half-power
    bandwidth ``2 zeta f`` is far below any affordable uniform spacing, yet
    the damping is only determined by data inside it.  An experimenter
    measuring frequency by frequency (stepped sine) therefore *zooms*: a
    survey on ``omega`` locates the peaks of the RMS sum over channels
    (:func:`peak_pick`), then frequencies are added around each peak,
    uniformly over ``bandwidths`` times the current half-power bandwidth
    estimate with ``points_per_bandwidth`` points per bandwidth, and measured;
    this repeats until every peak has at least ``points_per_bandwidth``
    samples strictly inside its half-power band.  The bandwidth estimate
    (distance between the first samples at or below half power) is an upper
    bound on a coarse grid, so each round shrinks it by about
    ``points_per_bandwidth / 2`` until it is resolved.  Only ``measure`` is
    called: no knowledge of the structure is used.  Written here because
    scipy/python-control have no adaptive frequency-response sampler.

    Parameters
    ----------
    measure : callable
        ``measure(w) -> H`` with ``w`` a strictly increasing array of new
        frequencies (rad/s) and ``H`` of shape ``(w.size, ny, nu)``: the
        experiment (e.g. an exact FRF with measurement noise).
    omega : (nf,) array
        Survey grid, strictly increasing, rad/s.
    n_peaks : int
        Number of resonances to resolve (the strongest peaks).
    points_per_bandwidth : int
        Required samples inside each half-power band (>= 2).
    bandwidths : float
        Width of each added band in units of the current bandwidth
        estimate (>= 1).
    max_rounds : int
        Refinement rounds at most; a ``RuntimeWarning`` says if some peak
        is still unresolved after them.
    prominence : float
        Peak prominence in natural-log amplitude (:func:`peak_pick`).
    progress : bool
        tqdm progress bar over the rounds.

    Returns
    -------
    omega : (nf2,) array
        The refined grid (survey plus zoom frequencies), strictly increasing.
    H : (nf2, ny, nu) complex array
        Measurements on it (each frequency measured once).
    info : dict
        ``rounds`` (number of refinement rounds), ``peaks`` (peak
        frequencies on the final grid), ``samples_in_band`` (per peak) and
        ``resolved`` (bool).

    Raises
    ------
    ValueError
        Bad parameters, ``measure`` returning the wrong shape, or no
        resonance peak in the survey.
    """
    from scipy.signal import find_peaks

    if not callable(measure):
        raise TypeError("measure must be a callable measure(w) -> H of shape (w.size, ny, nu)")
    w = as_frequency_grid(omega)
    if isinstance(n_peaks, bool) or not isinstance(n_peaks, (int, np.integer)) or n_peaks < 1:
        raise ValueError(f"n_peaks must be a positive integer, got {n_peaks!r}")
    if not points_per_bandwidth >= 2:
        raise ValueError(f"points_per_bandwidth must be >= 2, got {points_per_bandwidth!r}")
    if not bandwidths >= 1:
        raise ValueError(f"bandwidths must be >= 1, got {bandwidths!r}")
    ppb = int(points_per_bandwidth)

    def take(wn):
        Hn = np.asarray(measure(wn))
        if Hn.ndim != 3 or Hn.shape[0] != wn.size:
            raise ValueError(f"measure(w) must return shape ({wn.size}, ny, nu), got {Hn.shape}")
        return as_frd_array(Hn, nf=wn.size, name="measure(w)")

    H = take(w)
    rounds, resolved, peaks, counts = 0, False, np.zeros(0), []
    density = 2.0  # added points per band: bandwidths * density * points_per_bandwidth
    bar = tqdm(total=int(max_rounds), desc="zoom rounds", disable=not progress, leave=False)
    try:
        while True:
            r = rms_response(H)
            lr = np.log(np.maximum(r, np.max(r) * 1e-300))
            idx, _ = find_peaks(lr, prominence=prominence)
            if idx.size == 0:
                raise ValueError("no resonance peak found in the survey measurement")
            idx = sorted(idx, key=lambda k: -r[k])[: int(n_peaks)]
            new, counts, peaks = [], [], []
            for k in idx:
                lo, hi = _half_power_band(w, r, k)
                peaks.append(w[k])
                counts.append(hi - lo - 1)
                if hi - lo - 1 < ppb:
                    bw = w[hi] - w[lo]
                    n = int(np.ceil(bandwidths * density * ppb))
                    new.append(w[k] + bw * bandwidths / 2 * np.linspace(-1, 1, n + 1))
            resolved = not new
            if resolved or rounds >= max_rounds:
                break
            cand = np.unique(np.concatenate(new))
            cand = cand[(cand > 0)]
            # keep only frequencies not already measured (relative separation 1e-12)
            pos = np.searchsorted(w, cand)
            near = np.zeros(cand.size, bool)
            for off in (-1, 0):
                j = np.clip(pos + off, 0, w.size - 1)
                near |= np.abs(w[j] - cand) <= 1e-12 * cand
            cand = cand[~near]
            rounds += 1
            bar.update(1)
            if cand.size == 0:  # the band estimate did not shrink: sample it more densely
                density *= 2.0
                continue
            Hc = take(cand)
            wall = np.concatenate([w, cand])
            o = np.argsort(wall, kind="stable")
            w, H = wall[o], np.concatenate([H, Hc])[o]
    finally:
        bar.close()
    if not resolved:
        warnings.warn(f"refine_resonance_grid: some peaks are not resolved after {rounds} rounds "
                      f"(samples inside the half-power bands: {counts})", RuntimeWarning, stacklevel=2)
    o = np.argsort(peaks)
    return w, H, {"rounds": rounds, "peaks": np.asarray(peaks)[o],
                  "samples_in_band": np.asarray(counts)[o], "resolved": bool(resolved)}


# =========================================================== actuator terms
def _act_params(model):
    """Actuator gains and denominator coefficients ``a1 = p1+p2``, ``a0 = p1 p2``."""
    if not model.actuator_inputs:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    p = np.asarray(model.actuator_poles, complex)
    return (np.asarray(model.actuator_gain, float), np.real(p[:, 0] + p[:, 1]), np.real(p[:, 0] * p[:, 1]))


def _poles_from_coeffs(a1, a0):
    """``(p1, p2)`` with ``(s+p1)(s+p2) = s^2 + a1 s + a0``."""
    d = np.sqrt(complex(a1 * a1 - 4 * a0))
    p = np.array([(a1 - d) / 2, (a1 + d) / 2])
    return p.real if abs(d.imag) == 0 else p


def _act_factor(w, g, a1, a0):
    """``g (-w^2) / ((jw)^2 + a1 jw + a0)`` and its derivatives wrt g, a1, a0."""
    s = 1j * w
    den = s * s + a1 * s + a0
    A1 = s * s / den
    A = g * A1
    return A, A1, -A * s / den, -A / den


# ============================================ sampled-data (ZOH) measurement
def _check_hold_fs(hold_fs, w=None):
    if hold_fs is None:
        return None
    if isinstance(hold_fs, bool) or not np.isscalar(hold_fs) or not np.isfinite(hold_fs) or hold_fs <= 0:
        raise ValueError(f"hold_fs must be a positive sampling rate in Hz (or None), got {hold_fs!r}")
    if w is not None and np.max(w) >= np.pi * hold_fs:
        raise ValueError(f"frequencies up to {np.max(w):.4g} rad/s reach the Nyquist frequency "
                         f"{np.pi * hold_fs:.4g} rad/s of hold_fs={hold_fs} Hz")
    return 1.0 / float(hold_fs)


def zoh_factor(omega, hold_fs):
    """Frequency response of the zero-order hold, ``Z(w) = (1 - exp(-j w T)) / (j w T)``.

    ``T = 1/hold_fs``; ``Z = exp(-j w T/2) sinc(w T/2)``: the half-sample
    delay of a D/A converter that holds each sample (3.4.4).
    """
    w = as_frequency_grid(omega)
    T = _check_hold_fs(hold_fs, w)
    x = w * T
    return -np.expm1(-1j * x) / (1j * x)


def _act_factor_zoh1(w, a1, a0, T):
    """Exact ZOH-sampled FRF of ``s^2 / (s^2 + a1 s + a0)`` (unit gain) at ``z = exp(j w T)``.

    Controllable realisation ``[[0, 1], [-a0, -a1]], [0, 1]^T, [-a0, -a1], 1``
    discretised with the matrix exponential of the augmented matrix
    (exact for a held input, also for repeated poles).
    """
    from scipy.linalg import expm

    Ab = np.array([[0.0, 1.0, 0.0], [-a0, -a1, 1.0], [0.0, 0.0, 0.0]]) * T
    E = expm(Ab)
    (p, q), (r, t) = E[:2, :2]
    bd = E[:2, 2]
    z = np.exp(1j * w * T)
    det = (z - p) * (z - t) - q * r
    x1 = ((z - t) * bd[0] + q * bd[1]) / det
    x2 = (r * bd[0] + (z - p) * bd[1]) / det
    return 1.0 - a0 * x1 - a1 * x2


def _act_factor_zoh(w, g, a1, a0, T):
    """ZOH-sampled actuator factor ``g s^2/((s+p1)(s+p2))`` and its derivatives wrt g, a1, a0.

    The derivatives wrt ``a1``, ``a0`` are central differences (relative
    step 1e-6) of the closed-form 2-state discretisation; analytic ones would
    need the derivative of a matrix exponential.
    """
    A1 = _act_factor_zoh1(w, a1, a0, T)
    h1 = 1e-6 * max(abs(a1), 1e-6)
    h0 = 1e-6 * max(abs(a0), 1e-6)
    dA1 = g * (_act_factor_zoh1(w, a1 + h1, a0, T) - _act_factor_zoh1(w, a1 - h1, a0, T)) / (2 * h1)
    dA0 = g * (_act_factor_zoh1(w, a1, a0 + h0, T) - _act_factor_zoh1(w, a1, a0 - h0, T)) / (2 * h0)
    return g * A1, A1, dA1, dA0


def _q_infinity(form):
    """High-frequency limit of the modal fraction ``Q`` (1 for inertance, else 0)."""
    return 1.0 if form == "inertance" else 0.0


def sampled_frd(model, omega, hold_fs=None):
    """FRF of a modal model as measured through a zero-order hold at ``hold_fs`` Hz.

    An FFT-division experiment whose excitation passes a D/A converter that
    holds each sample (3.4.4, :mod:`cfs_support.experiment`) measures the
    FRF of the *sampled-data* system, not ``T(j w)`` of eq. 3.1.  Writing
    each input column as ``T_j = S_j A_j`` (modal sum plus residual ``S_j``,
    actuator factor ``A_j`` of eq. 5.2, ``A_j = 1`` without actuator) and
    ``S_j^inf`` for its high-frequency limit, the measured FRF is modelled as

    ``T_j^ZOH = Z S_j A_j + (A_j^ZOH - Z A_j) S_j^inf``

    with ``Z`` = :func:`zoh_factor` and ``A_j^ZOH`` the exact ZOH
    discretisation of the actuator factor (``A_j^ZOH = 1`` without
    actuator).  It is exact for the feed-through and the actuator poles and
    first order (the un-aliased term) for the decaying modal part, which is
    accurate when the modes lie far below the Nyquist frequency (on the CFS
    truth at 200 Hz: within 7e-5 of each channel's peak, against 28 %
    without the hold model).

    Parameters
    ----------
    model : ModalModel
    omega : (nf,) array
    hold_fs : float or None
        Sampling rate of the hold in Hz; ``None`` returns ``model.frd(omega)``.

    Returns
    -------
    (nf, ny, nu) complex array
    """
    if not isinstance(model, ModalModel):
        raise TypeError("model must be a ModalModel")
    w = as_frequency_grid(omega)
    T = _check_hold_fs(hold_fs, w)
    if T is None:
        return model.frd(w)
    Z = zoh_factor(w, hold_fs)
    A = model.actuator_factors(w)
    K = 1.0 - Z[:, None] * A
    g, a1, a0 = _act_params(model)
    for k, j in enumerate(model.actuator_inputs):
        K[:, j] = _act_factor_zoh(w, g[k], a1[k], a0[k], T)[0] - Z * A[:, j]
    Q = modal_factor(w, model.f, model.zeta, model.form)
    S = np.einsum("km,im,mj->kij", Q, model.c, model.b, optimize=True) + model.residual[None]
    Sinf = _q_infinity(model.form) * (model.c @ model.b) + model.residual
    return Z[:, None, None] * S * A[:, None, :] + K[:, None, :] * Sinf[None]


# ============================================================ parameter layout
class _Layout:
    """Parameter vector of eq. 3.4 (plus actuator terms) and the model's derivatives.

    Order: ``b`` (M x nu, row-major: b_1^(1)..b_J^(1), b_1^(2), ...), ``c``
    (mode-major: c_1^(1)..c_I^(1), ...), ``f`` (M), ``zeta`` (M), then the
    residual -- ``b^r`` (nu) and ``c^r`` (ny) for ``'rank1'`` (eq. 3.1), the
    ``ny x nu`` matrix for ``'full'``, nothing for ``'none'`` -- then per
    actuator input its gain ``m_j``, ``a1 = p1+p2`` and ``a0 = p1 p2``.
    """

    def __init__(self, M, ny, nu, form, residual, actuator_inputs, hold_T=None):
        self.hold_T = hold_T
        if residual not in ("rank1", "full", "none"):
            raise ValueError(f"residual must be 'rank1', 'full' or 'none', got {residual!r}")
        if form != "inertance" and residual != "none":
            residual = "none"
        self.M, self.ny, self.nu, self.form, self.residual = M, ny, nu, form, residual
        self.act = tuple(actuator_inputs)
        na = len(self.act)
        sizes = [("b", M * nu), ("c", M * ny), ("f", M), ("zeta", M)]
        if residual == "rank1":
            sizes += [("br", nu), ("cr", ny)]
        elif residual == "full":
            sizes += [("R", ny * nu)]
        sizes += [("gain", na), ("a1", na), ("a0", na)]
        self.sl = {}
        k = 0
        for name, n in sizes:
            self.sl[name] = slice(k, k + n)
            k += n
        self.N = k

    def pack(self, model):
        x = np.zeros(self.N)
        x[self.sl["b"]] = model.b.ravel()
        x[self.sl["c"]] = model.c.T.ravel()
        x[self.sl["f"]] = model.f
        x[self.sl["zeta"]] = model.zeta
        if self.residual == "rank1":
            U, s, Vt = np.linalg.svd(model.residual)
            x[self.sl["br"]] = np.sqrt(s[0]) * Vt[0]
            x[self.sl["cr"]] = np.sqrt(s[0]) * U[:, 0]
        elif self.residual == "full":
            x[self.sl["R"]] = model.residual.ravel()
        g, a1, a0 = _act_params(model)
        x[self.sl["gain"]], x[self.sl["a1"]], x[self.sl["a0"]] = g, a1, a0
        return x

    def parts(self, x):
        M, ny, nu = self.M, self.ny, self.nu
        b = x[self.sl["b"]].reshape(M, nu)
        c = x[self.sl["c"]].reshape(M, ny).T
        f = x[self.sl["f"]]
        z = x[self.sl["zeta"]]
        if self.residual == "rank1":
            R = np.outer(x[self.sl["cr"]], x[self.sl["br"]])
        elif self.residual == "full":
            R = x[self.sl["R"]].reshape(ny, nu)
        else:
            R = np.zeros((ny, nu))
        return b, c, f, z, R

    def model(self, x, info=None):
        b, c, f, z, R = self.parts(x)
        kw = {}
        if self.act:
            kw = dict(
                actuator_inputs=self.act,
                actuator_gain=x[self.sl["gain"]].copy(),
                actuator_poles=np.array(
                    [_poles_from_coeffs(a1, a0) for a1, a0 in zip(x[self.sl["a1"]], x[self.sl["a0"]])]
                ),
            )
        return ModalModel(f=f.copy(), zeta=np.abs(z), c=c.copy(), b=b.copy(), residual=R.copy(),
                          form=self.form, info=dict(info or {}), **kw)

    def names(self):
        out = []
        for m in range(self.M):
            out += [f"b[{m},{j}]" for j in range(self.nu)]
        for m in range(self.M):
            out += [f"c[{i},{m}]" for i in range(self.ny)]
        out += [f"f[{m}]" for m in range(self.M)] + [f"zeta[{m}]" for m in range(self.M)]
        if self.residual == "rank1":
            out += [f"br[{j}]" for j in range(self.nu)] + [f"cr[{i}]" for i in range(self.ny)]
        elif self.residual == "full":
            out += [f"R[{i},{j}]" for i in range(self.ny) for j in range(self.nu)]
        for key in ("gain", "a1", "a0"):
            out += [f"{key}[{j}]" for j in self.act]
        return out

    def evaluate(self, x, w, jac=False):
        """Model FRF ``T`` (nf, ny, nu) and, if asked, ``dT/dx`` (nf, ny, nu, N)."""
        M, ny, nu = self.M, self.ny, self.nu
        b, c, f, z, R = self.parts(x)
        nf = w.size
        W = w[:, None]
        den = (f[None, :] ** 2 - W**2) + 2j * f[None, :] * z[None, :] * W
        Q = modal_factor(w, f, z, self.form)
        A = np.ones((nf, nu), complex)
        act_terms = []
        for k, j in enumerate(self.act):
            Aj, A1, dA1, dA0 = _act_factor(w, x[self.sl["gain"]][k], x[self.sl["a1"]][k], x[self.sl["a0"]][k])
            A[:, j] = Aj
            act_terms.append((j, A1, dA1, dA0))
        Tb = np.einsum("km,im,mj->kij", Q, c, b, optimize=True) + R[None]
        T = Tb * A[:, None, :]
        if self.hold_T is not None:
            Z, K, zoh_terms = self._hold_terms(x, w, A)
            Sinf = _q_infinity(self.form) * (c @ b) + R
            T = Z[:, None, None] * T + K[:, None, :] * Sinf[None]
        if not jac:
            return T, None
        d = np.zeros((nf, ny, nu, self.N), complex)
        # b_mj: A_j Q_m c_im on column j
        db = np.zeros((nf, ny, nu, M, nu), complex)
        for j in range(nu):
            db[:, :, j, :, j] = A[:, j, None, None] * Q[:, None, :] * c[None, :, :]
        d[..., self.sl["b"]] = db.reshape(nf, ny, nu, M * nu)
        dc = np.zeros((nf, ny, nu, M, ny), complex)
        for i in range(ny):
            dc[:, i, :, :, i] = A[:, :, None] * Q[:, None, :] * b.T[None, :, :]
        d[..., self.sl["c"]] = dc.reshape(nf, ny, nu, M * ny)
        dQf = -Q * (2 * f[None, :] + 2j * z[None, :] * W) / den
        dQz = -Q * (2j * f[None, :] * W) / den
        cb = c[:, None, :] * b.T[None, :, :]  # (ny, nu, M)
        d[..., self.sl["f"]] = A[:, None, :, None] * dQf[:, None, None, :] * cb[None]
        d[..., self.sl["zeta"]] = A[:, None, :, None] * dQz[:, None, None, :] * cb[None]
        if self.residual == "rank1":
            br, cr = x[self.sl["br"]], x[self.sl["cr"]]
            o = self.sl["br"].start
            for j in range(nu):
                d[:, :, j, o + j] = A[:, j, None] * cr[None, :]
            o = self.sl["cr"].start
            for i in range(ny):
                d[:, i, :, o + i] = A * br[None, :]
        elif self.residual == "full":
            o = self.sl["R"].start
            for i in range(ny):
                for j in range(nu):
                    d[:, i, j, o + i * nu + j] = A[:, j]
        for k, (j, A1, dA1, dA0) in enumerate(act_terms):
            d[:, :, j, self.sl["gain"].start + k] = Tb[:, :, j] * A1[:, None]
            d[:, :, j, self.sl["a1"].start + k] = Tb[:, :, j] * dA1[:, None]
            d[:, :, j, self.sl["a0"].start + k] = Tb[:, :, j] * dA0[:, None]
        if self.hold_T is not None:
            d *= Z[:, None, None, None]
            d += K[:, None, :, None] * self._sinf_jacobian(x)[None]
            for k, (j, A1, dA1, dA0) in enumerate(act_terms):
                Ad1, dAd1, dAd0 = zoh_terms[k]
                for key, a_c, a_d in (("gain", A1, Ad1), ("a1", dA1, dAd1), ("a0", dA0, dAd0)):
                    d[:, :, j, self.sl[key].start + k] += (a_d - Z * a_c)[:, None] * Sinf[None, :, j]
        return T, d

    def _hold_terms(self, x, w, A):
        """``Z``, ``K_j = A_j^ZOH - Z A_j`` and per actuator the ZOH factor's derivatives."""
        T = self.hold_T
        xw = w * T
        Z = -np.expm1(-1j * xw) / (1j * xw)
        K = 1.0 - Z[:, None] * A
        terms = []
        for k, j in enumerate(self.act):
            Ad, Ad1, dAd1, dAd0 = _act_factor_zoh(w, x[self.sl["gain"]][k], x[self.sl["a1"]][k],
                                                  x[self.sl["a0"]][k], T)
            K[:, j] = Ad - Z * A[:, j]
            terms.append((Ad1, dAd1, dAd0))
        return Z, K, terms

    def _sinf_jacobian(self, x):
        """Derivatives ``(ny, nu, N)`` of the high-frequency limit ``S^inf = q_inf c b + R``."""
        M, ny, nu = self.M, self.ny, self.nu
        b, c, _, _, _ = self.parts(x)
        qi = _q_infinity(self.form)
        dS = np.zeros((ny, nu, self.N))
        ob, oc = self.sl["b"].start, self.sl["c"].start
        for m in range(M):
            for j in range(nu):
                dS[:, j, ob + m * nu + j] = qi * c[:, m]
            for i in range(ny):
                dS[i, :, oc + m * ny + i] = qi * b[m, :]
        if self.residual == "rank1":
            br, cr = x[self.sl["br"]], x[self.sl["cr"]]
            for j in range(nu):
                dS[:, j, self.sl["br"].start + j] = cr
            for i in range(ny):
                dS[i, :, self.sl["cr"].start + i] = br
        elif self.residual == "full":
            o = self.sl["R"].start
            for i in range(ny):
                for j in range(nu):
                    dS[i, j, o + i * nu + j] = 1.0
        return dS


# ============================================================ result object
@dataclass
class IdentificationResult:
    """Outcome of a modal fit.

    Attributes
    ----------
    model : ModalModel
        The fitted model.
    history : ndarray
        Scalar error ``||F||_1 = sum_ij f_ij`` (eq. 3.5) after each iteration;
        ``history[0]`` is the error of the starting model.  For
        :func:`fit_modal` the variable-projection entries are the errors
        with the residues at their least-squares values for the current
        poles.
    n_iter : int
        Number of iterations (thesis: Newton/steepest-descent steps; LM:
        Jacobian evaluations, i.e. accepted trust-region steps).
    wall_time : float
        Seconds.
    converged : bool
        Whether a convergence criterion (not an iteration limit, divergence
        or an interrupt) stopped the fit.
    message : str
        Why it stopped.
    method : str
    info : dict
        Engine-specific details (step types, resets, stages, ...).
    """

    model: ModalModel
    history: np.ndarray
    n_iter: int
    wall_time: float
    converged: bool
    message: str
    method: str
    info: dict = field(default_factory=dict, repr=False)

    @property
    def initial_error(self):
        """Error of the starting model."""
        return float(self.history[0])

    @property
    def final_error(self):
        """Error of the returned model."""
        return float(self.info.get("final_error", self.history[-1]))

    def report(self):
        """One-paragraph convergence report."""
        return (
            f"{self.method}: {'converged' if self.converged else 'NOT converged'} after {self.n_iter} "
            f"iterations in {self.wall_time:.2f} s; error {self.initial_error:.6g} -> {self.final_error:.6g}. "
            f"{self.message}"
        )


# ========================================================= thesis algorithm
def _resolve_freq_bounds(freq_bounds, f0):
    if freq_bounds is None:
        return np.zeros_like(f0), np.full_like(f0, np.inf)
    fb = np.asarray(freq_bounds, float)
    if fb.ndim == 0:
        if not (0 < fb):
            raise ValueError(f"a relative frequency bound must be positive, got {float(fb)}")
        return f0 * (1 - fb), f0 * (1 + fb)
    if fb.shape != (f0.size, 2) or not np.all(np.isfinite(fb)) or np.any(fb[:, 0] >= fb[:, 1]):
        raise ValueError(f"freq_bounds must be a relative tolerance or an (M, 2) array of (low, high), got shape {fb.shape}")
    return fb[:, 0], fb[:, 1]


def fit_thesis(
    omega,
    H,
    initial,
    *,
    max_iter=150,
    residual="rank1",
    free=None,
    freq_bounds=0.2,
    zeta_bounds=(1e-6, 0.5),
    pattern="NNS",
    xtol=1e-10,
    max_diverge=50,
    rcond=None,
    line_search_steps=30,
    damping_in_percent=True,
    hold_fs=None,
    progress=True,
):
    """The thesis's MIMO curve-fit algorithm (3.2), as written.

    Each iteration takes either a vector Newton step on the channel errors
    ``F = [f_ij]`` (eqs. 3.8-3.9, ``dx = -pinv(grad F) F``) or a vector
    steepest-descent step (eq. 3.12, ``dx = -(grad F)^T F``), then minimises
    ``||F(x + a dx)||_1`` over the step length ``a >= 0`` by bracketing and
    bisection (3.2.2).  The steps alternate as ``pattern`` (default
    ``'NNS'``: two Newton steps, one steepest-descent step, 3.2.3).  After each
    trial point a frequency outside its bounds is reset to its initial
    estimate and a damping beyond a limit is set to that limit (3.2.4).

    Decisions where 3.2 is not specific (documented here):

    * pseudo-inverse threshold: numpy's default ``rcond = max(IJ, N) * eps``
      (the LINPACK/MATLAB convention) unless ``rcond`` is given;
    * line search: ``a = 1`` is tried first, then doubled while the error
      decreases, or halved until it decreases (no step if it never does);
      the bracket is then refined by ``line_search_steps`` bisections.  The
      bound resets are applied to every trial point, so the accepted point is
      one that was evaluated;
    * stopping rule ("the scalar error diverges for a large number of steps,
      or the parameters stop changing"): stop when the relative parameter
      change stays below ``xtol`` for ``len(pattern)`` consecutive steps
      (converged), or the error has stayed above its best value for
      ``max_diverge`` consecutive steps, or after ``max_iter`` iterations;
      the best iterate (lowest ``||F||_1``) is returned;
    * units of the iterated parameters: frequencies in rad/s and dampings in
      percent (``damping_in_percent=True``), the units of Tables 3.1-3.3.
      Newton's minimum-norm step and steepest descent both depend on the
      parameter units; with dampings as fractions the steps are very badly
      scaled (Table 3.1 stalls near error 319 after 150 iterations instead
      of reaching ~6 with percent);
    * the residual of eq. 3.1 is the rank-one product ``b^r c^r``
      (``residual='rank1'``, eq. 3.4); ``'none'`` drops it.  A zero initial
      residual is started as ``b^r = 1, c^r = 0`` (same model; ``0, 0`` is a
      saddle from which neither factor can move);
    * ``converged`` means the stopping rule "parameters stop changing"
      fired; check ``final_error`` for the quality of the fit.  Actuator gains
      ``m_j`` are iterated (3.4.2); the actuator poles are held at the values
      in ``initial`` (chosen by the user in the thesis).

    Parameters
    ----------
    omega : (nf,) array
        Frequency grid, rad/s.
    H : (nf, ny, nu) array
        Measured FRF.
    initial : ModalModel
        Starting estimates (3.2.4); also fixes form and actuator inputs.
    max_iter : int
        Iteration limit (Tables 3.1/3.2 used 150).
    residual : {'rank1', 'none'}
    free : array of bool or dict, optional
        Which parameters may change (default: all except actuator poles).
        A dict maps parameter-block names (``'b'``, ``'c'``, ``'f'``,
        ``'zeta'``, ``'br'``, ``'cr'``, ``'gain'``) to boolean arrays of the
        block's shape (e.g. ``{'b': mask_of_shape_(M, nu)}``); unnamed blocks
        are free.
    freq_bounds : float or (M, 2) array or None
        Relative tolerance around the initial frequencies (default 20 %) or
        explicit ``(low, high)`` per mode; ``None`` means no bound.
    zeta_bounds : (float, float)
        Damping limits inside (0, 1).
    pattern : str
        Step sequence of ``'N'`` (Newton) and ``'S'`` (steepest descent).
    hold_fs : float, optional
        The data were measured through a zero-order hold at this sampling
        rate (Hz): the model is compared as :func:`sampled_frd` (an
        addition, not in the thesis).
    progress : bool
        Show a tqdm progress bar.

    Returns
    -------
    IdentificationResult
        ``info`` holds ``'steps'`` (step type per iteration), ``'step_length'``,
        ``'resets'`` (number of frequency resets / damping clips per
        iteration) and ``'F'`` (final channel errors).
    """
    if not isinstance(initial, ModalModel):
        raise TypeError("initial must be a ModalModel")
    w, A = _check_data(omega, H, shape=(initial.ny, initial.nu))
    zlo, zhi = _check_zeta_bounds(zeta_bounds)
    if residual not in ("rank1", "none"):
        raise ValueError("fit_thesis supports residual='rank1' (eq. 3.1) or 'none'")
    if not pattern or set(pattern) - {"N", "S"}:
        raise ValueError(f"pattern must be a non-empty string of 'N' and 'S', got {pattern!r}")
    lay = _Layout(initial.n_modes, initial.ny, initial.nu, initial.form, residual, initial.actuator_inputs,
                  hold_T=_check_hold_fs(hold_fs, w))
    x0 = lay.pack(initial)
    if residual == "rank1" and not np.any(x0[lay.sl["br"]]) and not np.any(x0[lay.sl["cr"]]):
        # b^r = c^r = 0 is a saddle of the bilinear term (zero gradient for both); start from
        # b^r = 1, c^r = 0 instead: the same model, but c^r can move.
        x0[lay.sl["br"]] = 1.0
    mask = _free_mask(lay, free, default_fixed=("a1", "a0"))
    _check_n_modes(initial.n_modes, w.size, initial.ny * initial.nu)
    fmin, fmax = _resolve_freq_bounds(freq_bounds, initial.f)
    f_init = initial.f.copy()
    fs, zs = lay.sl["f"], lay.sl["zeta"]
    unit = np.ones(lay.N)
    if damping_in_percent:
        unit[zs] = 100.0
    unit_free = unit[mask]

    def project(x):
        x = x.copy()
        f = x[fs]
        out = (f < fmin) | (f > fmax)
        f[out] = f_init[out]
        z = x[zs]
        nz = int(np.sum((z < zlo) | (z > zhi)))
        x[zs] = np.clip(z, zlo, zhi)
        return x, int(out.sum()), nz

    def F_of(x, jac=False):
        T, d = lay.evaluate(x, w, jac=jac)
        E = T - A
        F = np.sum(E.real**2 + E.imag**2, axis=0)
        if not jac:
            return F, None
        JF = 2 * np.real(np.einsum("kij,kijn->ijn", np.conj(E), d, optimize=True))
        return F, JF.reshape(-1, lay.N)[:, mask]

    def phi(x):
        return float(F_of(x)[0].sum())

    t0 = time.perf_counter()
    x, _, _ = project(x0)
    err = phi(x)
    history = [err]
    best_x, best_err = x.copy(), err
    steps, lengths, resets = [], [], []
    stall = diverge = 0
    message = f"iteration limit max_iter={max_iter} reached"
    converged = False
    n_iter = 0
    bar = tqdm(total=max_iter, desc="thesis fit", disable=not progress, leave=False)
    try:
        for it in range(max_iter):
            kind = pattern[it % len(pattern)]
            F, J = F_of(x, jac=True)
            J = J / unit_free[None, :]  # Jacobian w.r.t. the parameters in their units
            Fv = F.ravel()
            if kind == "N":
                dfree = -np.linalg.pinv(J, rcond=rcond if rcond is not None else max(J.shape) * np.finfo(float).eps) @ Fv
            else:
                dfree = -J.T @ Fv
            dx = np.zeros(lay.N)
            dx[mask] = dfree / unit_free
            a, x_new, e_new = _line_minimise(lambda t: project(x + t * dx)[0], phi, err, line_search_steps)
            x_new, nfr, nzc = project(x + a * dx) if a > 0 else (x, 0, 0)
            rel = np.linalg.norm(x_new - x) / max(np.linalg.norm(x), 1e-300)
            x, err = x_new, (e_new if a > 0 else err)
            n_iter += 1
            history.append(err)
            steps.append(kind)
            lengths.append(a)
            resets.append((nfr, nzc))
            if err < best_err:
                best_x, best_err, diverge = x.copy(), err, 0
            else:
                diverge += 1
            stall = stall + 1 if rel < xtol else 0
            bar.update(1)
            bar.set_postfix(error=f"{err:.4g}")
            if stall >= len(pattern):
                converged = True
                message = f"parameters stopped changing (relative change < {xtol:g} for {stall} consecutive steps)"
                break
            if diverge >= max_diverge:
                message = f"error stayed above its best value for {diverge} consecutive steps (divergence)"
                break
    except KeyboardInterrupt:
        message = "interrupted by user (KeyboardInterrupt); best-so-far model returned"
        converged = False
    finally:
        bar.close()
    F_final = F_of(best_x)[0]
    return IdentificationResult(
        model=lay.model(best_x, info={"method": "thesis"}),
        history=np.asarray(history),
        n_iter=n_iter,
        wall_time=time.perf_counter() - t0,
        converged=converged,
        message=message,
        method="thesis (Newton/pinv + steepest descent, 3.2)",
        info={"steps": "".join(steps), "step_length": np.asarray(lengths), "resets": resets,
              "F": F_final, "final_error": float(F_final.sum()), "parameter_names": lay.names()},
    )


def _line_minimise(point, phi, phi0, n_bisect):
    """Minimise ``phi(point(a))`` over ``a >= 0`` by bracketing and bisection (3.2.2).

    Returns ``(a, x, phi)``; ``a = 0`` if no decrease was found.
    """
    cache = {}

    def val(a):
        if a not in cache:
            xa = point(a)
            v = phi(xa)
            cache[a] = (v if np.isfinite(v) else np.inf, xa)
        return cache[a][0]

    t = 1.0
    if val(t) < phi0:
        lo, mid = 0.0, t
        for _ in range(60):
            if val(2 * mid) < val(mid):
                lo, mid = mid, 2 * mid
            else:
                break
        hi = 2 * mid
    else:
        found = False
        for _ in range(60):
            t /= 2
            if val(t) < phi0:
                found = True
                break
        if not found:
            return 0.0, None, phi0
        lo, mid, hi = 0.0, t, 2 * t
    cache[0.0] = (phi0, None)
    for _ in range(n_bisect):
        if hi - mid > mid - lo:
            p = 0.5 * (mid + hi)
            if val(p) < val(mid):
                lo, mid = mid, p
            else:
                hi = p
        else:
            p = 0.5 * (lo + mid)
            if val(p) < val(mid):
                hi, mid = mid, p
            else:
                lo = p
    return mid, cache[mid][1], cache[mid][0]


def _free_mask(lay, free, default_fixed=()):
    mask = np.ones(lay.N, bool)
    for key in default_fixed:
        if key in lay.sl:
            mask[lay.sl[key]] = False
    if free is None:
        return mask
    if isinstance(free, dict):
        for key, val in free.items():
            if key not in lay.sl:
                raise ValueError(f"unknown parameter block {key!r} in free; known: {sorted(lay.sl)}")
            v = np.asarray(val, bool)
            sl = lay.sl[key]
            n = sl.stop - sl.start
            if key == "c" and v.ndim == 2:
                v = v.T  # c is stored mode-major
            v = v.ravel()
            if v.size not in (1, n):
                raise ValueError(f"free[{key!r}] must have {n} entries, got {v.size}")
            mask[sl] = np.broadcast_to(v, (n,))
        return mask
    m = np.asarray(free, bool)
    if m.shape != (lay.N,):
        raise ValueError(f"free must be a dict of blocks or a boolean vector of length {lay.N}")
    return m.copy()


# ====================================================== residue estimation
def _basis(w, f, z, form, A_j, residual, zoh=None):
    Q = modal_factor(w, f, z, form)
    if residual:
        Q = np.hstack([Q, np.ones((w.size, 1))])
    if zoh is None:
        return Q * A_j[:, None]
    Z, K_j = zoh  # sampled_frd: Z S A + K S_inf
    Qi = np.full(Q.shape[1], _q_infinity(form))
    if residual:
        Qi[-1] = 1.0
    return Z[:, None] * Q * A_j[:, None] + K_j[:, None] * Qi[None, :]


def _zoh_columns(w, model, T):
    """``Z`` and ``K`` (nf, nu) of :func:`sampled_frd` for the actuator factors of ``model``."""
    Z = -np.expm1(-1j * w * T) / (1j * w * T)
    A = np.ones((w.size, model.nu), complex) if model is None else model.actuator_factors(w)
    K = 1.0 - Z[:, None] * A
    if model is not None:
        g, a1, a0 = _act_params(model)
        for k, j in enumerate(model.actuator_inputs):
            K[:, j] = _act_factor_zoh(w, g[k], a1[k], a0[k], T)[0] - Z * A[:, j]
    return Z, K


def fit_residues(omega, H, f, zeta, *, form="inertance", residual=True, actuator=None, hold_fs=None):
    """Linear least squares for the residue matrices at fixed poles.

    For fixed ``f`` and ``zeta`` eq. 3.1 is linear in the residues
    ``R^(m) = c^(m) b^(m)`` (and the residual), so each input column is one
    real least-squares problem shared by all outputs.

    Parameters
    ----------
    omega, H : frequency grid and FRF (nf, ny, nu)
    f, zeta : (M,) arrays
    form : str
    residual : bool
        Include a constant residual (inertance only).
    actuator : ModalModel, optional
        Model whose actuator factors (eq. 5.2) multiply the columns.
    hold_fs : float, optional
        Data measured through a zero-order hold at this rate (Hz):
        the basis is that of :func:`sampled_frd`.

    Returns
    -------
    R : (M, ny, nu) array
        Residue matrices.
    D : (ny, nu) array
        Residual (zeros if not fitted).
    """
    w, A = _check_data(omega, H)
    f = np.atleast_1d(np.asarray(f, float))
    z = np.atleast_1d(np.asarray(zeta, float))
    ny, nu = A.shape[1:]
    res = residual and form == "inertance"
    Af = np.ones((w.size, nu), complex) if actuator is None else actuator.actuator_factors(w)
    Th = _check_hold_fs(hold_fs, w)
    if Th is not None:
        if actuator is None:
            Zh = -np.expm1(-1j * w * Th) / (1j * w * Th)
            Kh = np.repeat((1.0 - Zh)[:, None], nu, axis=1)
        else:
            Zh, Kh = _zoh_columns(w, actuator, Th)
    M = f.size
    R = np.zeros((M, ny, nu))
    D = np.zeros((ny, nu))
    for j in range(nu):
        Phi = _basis(w, f, z, form, Af[:, j], res, None if Th is None else (Zh, Kh[:, j]))
        Pr = np.vstack([Phi.real, Phi.imag])
        Y = np.vstack([A[:, :, j].real, A[:, :, j].imag])
        X = np.linalg.lstsq(Pr, Y, rcond=None)[0]
        R[:, :, j] = X[:M]
        if res:
            D[:, j] = X[M]
    return R, D


def _rank1_split(R):
    """Split residues ``R^(m)`` (M, ny, nu) into balanced ``c`` (ny, M), ``b`` (M, nu) by SVD."""
    M, ny, nu = R.shape
    c = np.zeros((ny, M))
    b = np.zeros((M, nu))
    for m in range(M):
        U, s, Vt = np.linalg.svd(R[m])
        c[:, m] = np.sqrt(s[0]) * U[:, 0]
        b[m, :] = np.sqrt(s[0]) * Vt[0]
    return c, b


# ===================================================== LSCF initial poles
def lscf_poles(omega, H, order, zeta_max=0.2, weight=None):
    """Physical poles of a least-squares complex-frequency (LSCF) fit.

    Common-denominator rational fit ``H_o(w) = N_o(z) / A(z)`` of all
    channels ``o`` with the discrete-time basis ``z = exp(j w Ts)``,
    ``Ts = pi / max(w)``, denominator monic in its highest power; the
    numerators are eliminated in the normal equations (reduced normal
    equations of the LSCF / PolyMAX method), so the cost is small for many
    channels.  Written out because neither scipy nor python-control offers a
    multichannel frequency-domain rational fit.

    Parameters
    ----------
    omega : (nf,) array
    H : (nf, ny, nu) array
    order : int or sequence of int
        Denominator order(s); each yields up to ``order/2`` modes.
    zeta_max : float
        Poles with damping outside ``(0, zeta_max)`` or frequency outside the
        grid's range are discarded.
    weight : (ny, nu) array, optional
        Channel weights (default: each channel scaled to unit RMS).

    Returns
    -------
    list of (f, zeta) array pairs, one per order (sorted by frequency).
    """
    w, A = _check_data(omega, H)
    orders = [int(order)] if np.ndim(order) == 0 else [int(n) for n in order]
    nmax = max(orders)
    if min(orders) < 1 or nmax >= w.size:
        raise ValueError(f"LSCF orders must be between 1 and nf-1={w.size - 1}, got {orders}")
    Hc = A.reshape(w.size, -1)
    if weight is None:
        s = np.sqrt(np.mean(np.abs(Hc) ** 2, axis=0))
        wt = np.where(s > 0, 1 / np.where(s > 0, s, 1), 0.0)
    else:
        wt = np.asarray(weight, float).ravel()
    Hc = Hc * wt[None, :]
    Ts = np.pi / w[-1]
    Om = np.exp(1j * w[:, None] * Ts * np.arange(nmax + 1)[None, :])
    Rfull = np.real(Om.conj().T @ Om)
    Sfull = -np.real(np.einsum("kr,ko,ks->ors", Om.conj(), Hc, Om, optimize=True))
    Tfull = np.real(np.einsum("kr,k,ks->rs", Om.conj(), np.sum(np.abs(Hc) ** 2, axis=1), Om, optimize=True))
    out = []
    for n in orders:
        Rn = Rfull[: n + 1, : n + 1]
        Sn = Sfull[:, : n + 1, : n + 1]
        X = np.linalg.solve(Rn, Sn)  # R^-1 S_o, batched (o, n+1, n+1)
        Mred = Tfull[: n + 1, : n + 1] - np.einsum("ors,ort->st", Sn, X, optimize=True)
        try:
            a = np.linalg.solve(Mred[:n, :n], -Mred[:n, n])
        except np.linalg.LinAlgError:
            a = np.linalg.lstsq(Mred[:n, :n], -Mred[:n, n], rcond=None)[0]
        coeffs = np.concatenate([a, [1.0]])
        z = np.roots(coeffs[::-1])
        z = z[np.abs(z) > 0]
        s = np.log(z) / Ts
        s = s[s.imag > 0]
        fm = np.abs(s)
        zm = -s.real / fm
        keep = (zm > 0) & (zm < zeta_max) & (fm >= w[0]) & (fm <= w[-1])
        o = np.argsort(fm[keep])
        out.append((fm[keep][o], zm[keep][o]))
    return out


def _stable_candidates(pole_sets, tol_f, tol_z):
    """Poles of the highest order with the number of lower orders that agree (stabilisation)."""
    f_top, z_top = pole_sets[-1]
    counts = np.zeros(f_top.size, int)
    for k in range(f_top.size):
        fr, zr = f_top[k], z_top[k]
        for fs, zs in reversed(pole_sets[:-1]):
            if fs.size == 0:
                break
            i = np.argmin(np.abs(fs - fr))
            if abs(fs[i] - fr) <= tol_f * fr and abs(zs[i] - zr) <= tol_z * zr:
                counts[k] += 1
                fr, zr = fs[i], zs[i]
            else:
                break
    return f_top, z_top, counts


def initial_estimates(
    omega,
    H,
    n_modes,
    *,
    form="inertance",
    residual=True,
    actuator_inputs=(),
    actuator_poles=None,
    actuator_gain=None,
    orders=None,
    zeta_max=0.2,
    tol_f=2e-3,
    tol_zeta=0.15,
    min_stable=3,
    allow_unstable=False,
    return_info=False,
    hold_fs=None,
):
    """Fully automatic initial estimates of a modal model (no hand tuning).

    1. LSCF pole estimates (:func:`lscf_poles`) for a range of even model
       orders (default ``2 .. max(4M, 2M + 24)`` capped by the data); the
       poles of the highest order that persist through at least
       ``min_stable`` lower orders (frequency within ``tol_f``, damping within
       ``tol_zeta``, relative) are the stable candidates (a stabilisation
       diagram).
    2. Residues of all candidates by linear least squares
       (:func:`fit_residues`); the ``n_modes`` candidates with the largest
       peak contribution ``||R^(m)||_F / (2 zeta_m)`` are kept (stable ones
       first).  Peaks of the RMS sum (:func:`peak_pick`) that no stable
       pole explains are added as candidates.  If fewer than ``n_modes``
       stable poles / peaks exist, a ``ValueError`` says the data do not
       support that many modes (``allow_unstable=True`` fills up with the
       strongest unstable poles instead).
    3. Residues for the chosen poles by linear least squares, each split into
       ``c^(m)`` and ``b^(m)`` by its dominant singular pair (rank one).

    Parameters
    ----------
    omega : (nf,) array
    H : (nf, ny, nu) array
    n_modes : int
        Number of modes ``M`` to fit.
    form : {'inertance', 'mobility', 'receptance'}
    residual : bool
        Fit a quasi-static residual (inertance only).
    actuator_inputs, actuator_poles, actuator_gain :
        Actuator dynamics (eq. 5.2) of displacement-commanded inputs; the
        poles are taken as given (initial values).  Without poles, the
        thesis's first guess is used: above the band, ``(2, 4) * max(omega)``.
    return_info : bool
        Also return a dict with the stabilisation data.
    hold_fs : float, optional
        Data measured through a zero-order hold at this rate (Hz); the
        residues are fitted with the basis of :func:`sampled_frd`.

    Returns
    -------
    ModalModel (and dict if ``return_info``)
    """
    w, A = _check_data(omega, H)
    ny, nu = A.shape[1:]
    if form not in FORMS:
        raise ValueError(f"form must be one of {FORMS}, got {form!r}")
    _check_n_modes(n_modes, w.size, ny * nu, n_unknowns=n_modes * (ny + nu + 2))
    M = int(n_modes)
    if len(tuple(np.atleast_1d(actuator_inputs))) and actuator_poles is None:
        # 3.5.2: "The first estimate was that the poles were above the frequency range of interest"
        actuator_poles = np.tile([2.0 * w[-1], 4.0 * w[-1]], (len(tuple(np.atleast_1d(actuator_inputs))), 1))
    template = ModalModel(f=np.ones(1), zeta=np.full(1, 0.01), c=np.zeros((ny, 1)), b=np.zeros((1, nu)),
                          form=form, actuator_inputs=actuator_inputs, actuator_gain=actuator_gain,
                          actuator_poles=actuator_poles)
    if orders is None:
        nmax = min(max(4 * M, 2 * M + 24), w.size - 1)
        orders = list(range(2, nmax + 1, 2))
    pole_sets = lscf_poles(w, A, orders, zeta_max=zeta_max)
    f_c, z_c, counts = _stable_candidates(pole_sets, tol_f, tol_zeta)
    source = ["lscf"] * f_c.size
    stable = counts >= min_stable
    fp, zp = peak_pick(w, A, M, zeta_max=zeta_max)
    for fk, zk in zip(fp, zp):
        near = np.abs(f_c - fk) <= 0.01 * fk
        if not np.any(near & stable):
            f_c = np.append(f_c, fk)
            z_c = np.append(z_c, zk)
            counts = np.append(counts, 0)
            stable = np.append(stable, True)  # a resonance peak supports a mode
            source.append("peak")
    if f_c.size == 0:
        raise ValueError("no modes could be found in the data (no resonance peaks)")
    n_supported = int(stable.sum())
    if n_supported < M and not allow_unstable:
        raise ValueError(
            f"more modes than the data can support: n_modes={M} but only {n_supported} stable poles / "
            f"resonance peaks were found (pass allow_unstable=True or an initial model to force {M})"
        )
    Rc, _ = fit_residues(w, A, f_c, z_c, form=form, residual=residual, actuator=template, hold_fs=hold_fs)
    score = np.linalg.norm(Rc.reshape(f_c.size, -1), axis=1) / (2 * z_c)
    # stable LSCF poles first, then resonance peaks no stable pole explains, then the rest
    tier = np.where(stable, np.where(np.asarray(source) == "lscf", 0, 1), 2)
    rank = np.lexsort((-score, tier))
    chosen = np.sort(rank[:M])
    f0, z0 = f_c[chosen], z_c[chosen]
    if f0.size < M:
        raise ValueError(
            f"more modes than the data can support: only {f0.size} distinct modes were found for n_modes={M}"
        )
    R, D = fit_residues(w, A, f0, z0, form=form, residual=residual, actuator=template, hold_fs=hold_fs)
    c, b = _rank1_split(R)
    model = ModalModel(f=f0, zeta=z0, c=c, b=b, residual=D if form == "inertance" else None, form=form,
                       actuator_inputs=template.actuator_inputs, actuator_gain=template.actuator_gain,
                       actuator_poles=template.actuator_poles, info={"method": "initial_estimates"})
    if return_info:
        return model, {"pole_sets": pole_sets, "orders": list(orders), "candidates_f": f_c,
                       "candidates_zeta": z_c, "stability_count": counts, "score": score,
                       "chosen": chosen, "source": [source[k] for k in chosen]}
    return model


# ============================================================ best method
def _varpro(w, A, Wc, f0, z0, form, residual, act_model, fit_act, zeta_bounds, max_nfev, bar, hist, hold_T=None,
            f_bounds=None):
    """Variable projection on (f, zeta[, actuator a1, a0]); residues by linear LS.

    Returns optimised ``f, zeta``, actuator coefficients and the least-squares result.
    """
    nf, ny, nu = A.shape
    M = f0.size
    res = residual and form == "inertance"
    g, a1_0, a0_0 = _act_params(act_model)
    act = act_model.actuator_inputs
    na = len(act) if fit_act else 0
    theta0 = np.concatenate([f0, z0, a1_0 if na else [], a0_0 if na else []])
    Y = [np.vstack([A[:, :, j].real, A[:, :, j].imag]) for j in range(nu)]
    W = np.asarray(w)[:, None]
    if hold_T is not None:
        Zh = -np.expm1(-1j * w * hold_T) / (1j * w * hold_T)
    state = {}

    def compute(theta):
        key = theta.tobytes()
        if state.get("key") == key:
            return state["r"], state["J"]
        f, z = theta[:M], theta[M:2 * M]
        den = (f[None, :] ** 2 - W**2) + 2j * f[None, :] * z[None, :] * W
        Q = modal_factor(w, f, z, form)
        dQf = -Q * (2 * f[None, :] + 2j * z[None, :] * W) / den
        dQz = -Q * (2j * f[None, :] * W) / den
        r_all, J_all = [], []
        p = M + (1 if res else 0)
        for j in range(nu):
            if j in act:
                k = act.index(j)
                a1k, a0k = (theta[2 * M + k], theta[2 * M + na + k]) if na else (a1_0[k], a0_0[k])
                Aj, _, dA1, dA0 = _act_factor(w, g[k], a1k, a0k)
                if hold_T is not None:
                    Adj, _, dAd1, dAd0 = _act_factor_zoh(w, g[k], a1k, a0k, hold_T)
            else:
                Aj, dA1, dA0 = np.ones(nf, complex), None, None
                Adj = np.ones(nf, complex)
            base = np.hstack([Q, np.ones((nf, 1))]) if res else Q
            if hold_T is None:
                Phi = base * Aj[:, None]
                Zm = np.ones(nf)
            else:
                Zm = Zh
                Qi = np.full(base.shape[1], _q_infinity(form))
                if res:
                    Qi[-1] = 1.0
                Phi = Zh[:, None] * base * Aj[:, None] + (Adj - Zh * Aj)[:, None] * Qi[None, :]
            Pr = np.vstack([Phi.real, Phi.imag])
            Qo, Ro = np.linalg.qr(Pr)
            try:
                X = sla.solve_triangular(Ro, Qo.T @ Y[j])
                if not np.all(np.isfinite(X)):
                    raise np.linalg.LinAlgError
            except (np.linalg.LinAlgError, ValueError):
                X = np.linalg.lstsq(Pr, Y[j], rcond=None)[0]
            r = (Y[j] - Pr @ X) * Wc[None, :, j]
            Jj = np.zeros((2 * nf, ny, theta0.size))

            def perp(G):
                return G - Qo @ (Qo.T @ G)

            for m in range(M):
                for dQ, col in ((dQf, m), (dQz, M + m)):
                    d = dQ[:, m] * Aj * Zm
                    dr = np.concatenate([d.real, d.imag])
                    Jj[:, :, col] = -perp(np.outer(dr, X[m])) * Wc[None, :, j]
            if na and j in act:
                k = act.index(j)
                zoh_d = {} if hold_T is None else {2 * M + k: dAd1, 2 * M + na + k: dAd0}
                for dA, col in ((dA1, 2 * M + k), (dA0, 2 * M + na + k)):
                    dP = base * dA[:, None]
                    if hold_T is not None:
                        dP = Zh[:, None] * dP + (zoh_d[col] - Zh * dA)[:, None] * Qi[None, :]
                    G = np.vstack([dP.real, dP.imag]) @ X
                    Jj[:, :, col] = -perp(G) * Wc[None, :, j]
            r_all.append(r.ravel())
            J_all.append(Jj.reshape(-1, theta0.size))
        rv = np.concatenate(r_all)
        Jv = np.vstack(J_all)
        state.update(key=key, r=rv, J=Jv)
        return rv, Jv

    def fun(theta):
        r, _ = compute(theta)
        return r

    def jac(theta):
        r, J = compute(theta)
        hist.append(float(r @ r))
        bar.update(1)
        bar.set_postfix(stage="poles", error=f"{hist[-1]:.4g}")
        return J

    zlo, zhi = zeta_bounds
    flo, fhi = (np.full(M, 1e-12), np.full(M, np.inf)) if f_bounds is None else f_bounds
    lb = np.concatenate([np.maximum(flo, 1e-12), np.full(M, zlo), np.full(2 * na, 1e-12)])
    ub = np.concatenate([fhi, np.full(M, zhi), np.full(2 * na, np.inf)])
    theta0 = np.clip(theta0, lb, ub)
    sol = least_squares(fun, theta0, jac=jac, bounds=(lb, ub), method="trf", x_scale="jac",
                        ftol=1e-12, xtol=1e-12, gtol=1e-12, max_nfev=max_nfev)
    return sol


def fit_modal(
    omega,
    H,
    n_modes=None,
    *,
    initial=None,
    form="inertance",
    residual="full",
    weight=None,
    actuator_inputs=(),
    actuator_poles=None,
    actuator_gain=None,
    fit_actuator_poles=False,
    zeta_bounds=(1e-6, 0.5),
    freq_bounds=None,
    free=None,
    varpro=True,
    max_nfev=200,
    tol=1e-12,
    allow_unstable=False,
    hold_fs=None,
    progress=True,
):
    """Best-practice modal fit: variable projection + Levenberg-Marquardt polish.

    Stage 1 (``varpro=True``): variable projection on the poles.  For fixed
    ``f, zeta`` (and actuator poles) eq. 3.1 is linear in the residue
    matrices ``R^(m)`` and the residual, which are eliminated by linear least
    squares; a trust-region least-squares solver iterates on the poles only
    (Kaufman's analytic Jacobian).  The starting weights do not matter here,
    so wrong-sign or tiny initial weights are harmless.
    Stage 2: every residue is split into ``c^(m) b^(m)`` by its dominant
    singular pair, and all parameters of the rank-one model (eq. 3.1) are
    polished by trust-region reflective least squares
    (:func:`scipy.optimize.least_squares`) on the stacked real and imaginary
    errors of all channels and frequencies, with an analytic Jacobian.  The
    modal-weight gauge (5.3.1) is removed by holding, per mode, the largest
    input weight fixed.  The cost ``sum |E|^2`` is the thesis's
    ``||F||_1`` (eq. 3.5 summed).

    Parameters
    ----------
    omega : (nf,) array
        Strictly increasing frequency grid, rad/s.
    H : (nf, ny, nu) array
        Measured FRF.
    n_modes : int, optional
        Number of modes (needed without ``initial``).
    initial : ModalModel, optional
        Starting model; default :func:`initial_estimates`.
    form : str
        Used only when ``initial`` is not given.
    residual : {'full', 'rank1', 'none'}
        Quasi-static residual: a full ``ny x nu`` matrix (default), the
        thesis's rank-one ``b^r c^r``, or none.
    weight : (ny, nu) array, optional
        Channel weights on the errors.
    actuator_inputs, actuator_poles, actuator_gain :
        Actuator dynamics (eq. 5.2), used when ``initial`` is not given.
    fit_actuator_poles : bool
        Also fit ``p1 + p2`` and ``p1 p2`` of each actuator.  The gains
        ``m_j`` are held (they only rescale a column, which ``b`` and the
        residual absorb).
    zeta_bounds : (float, float)
        Damping bounds inside (0, 1).
    freq_bounds : float or (M, 2) array, optional
        Limits on the frequencies (3.2.4): a relative tolerance around the
        initial frequencies (e.g. 0.2) or explicit ``(low, high)`` per mode.
        Default ``None``: only ``f > 0``.  Bounds keep the pole search from
        trading a mode for the quasi-static residual (a frequency running to
        0 or far above the band) when two modes start nearly coincident.
    free : dict or bool array, optional
        Restrict the free parameters (as in :func:`fit_thesis`); disables
        stage 1.
    varpro : bool
        Run stage 1.
    max_nfev : int
        Function-evaluation limit per stage.
    tol : float
        Relative cost / step / gradient tolerance of the polish.
    allow_unstable : bool
        Passed to :func:`initial_estimates`.
    hold_fs : float, optional
        The data were measured through a zero-order hold (the D/A converter
        of 3.4.4) at this sampling rate in Hz: the model is fitted as
        :func:`sampled_frd` sees it, so the returned ``model`` describes the
        continuous-time structure.  Without it the half-sample delay of the
        hold biases the frequencies and dampings of an FFT-division
        experiment (on the CFS data: dampings of the 14 rad/s pair by
        25-45 %).
    progress : bool
        tqdm progress bar.

    Returns
    -------
    IdentificationResult
    """
    w, A = _check_data(omega, H)
    nf, ny, nu = A.shape
    zlo, zhi = _check_zeta_bounds(zeta_bounds)
    Wc = _check_channel_weight(weight, ny, nu)
    if initial is None:
        if n_modes is None:
            raise ValueError("give n_modes or an initial ModalModel")
        initial = initial_estimates(w, A, n_modes, form=form, residual=residual != "none",
                                    actuator_inputs=actuator_inputs, actuator_poles=actuator_poles,
                                    actuator_gain=actuator_gain, allow_unstable=allow_unstable,
                                    hold_fs=hold_fs)
    elif not isinstance(initial, ModalModel):
        raise TypeError("initial must be a ModalModel")
    if (initial.ny, initial.nu) != (ny, nu):
        raise ValueError(f"H has {ny} outputs x {nu} inputs but the initial model has {initial.ny} x {initial.nu}")
    M = initial.n_modes
    hold_T = _check_hold_fs(hold_fs, w)
    f_bounds = None if freq_bounds is None else _resolve_freq_bounds(freq_bounds, initial.f)
    lay = _Layout(M, ny, nu, initial.form, residual, initial.actuator_inputs, hold_T=hold_T)
    n_unknowns = M * (ny + nu + 1) + (ny * nu if lay.residual == "full" else 0)
    _check_n_modes(M, nf, ny * nu, n_unknowns=n_unknowns)
    t0 = time.perf_counter()
    hist = []
    stages = []
    _INTERRUPT_BEST.clear()
    bar = tqdm(total=2 * max_nfev, desc="modal fit", disable=not progress, leave=False)
    model = initial
    interrupted = False
    message = ""
    try:
        hist.append(_weighted_cost(initial, w, A, Wc, hold_fs))
        if varpro and free is None:
            sol = _varpro(w, A, Wc, initial.f.copy(), np.clip(initial.zeta, zlo, zhi), initial.form,
                          lay.residual != "none", initial, fit_actuator_poles, (zlo, zhi), max_nfev, bar, hist,
                          hold_T=hold_T, f_bounds=f_bounds)
            th = sol.x
            na = len(initial.actuator_inputs) if fit_actuator_poles else 0
            g, a1, a0 = _act_params(initial)
            if na:
                a1, a0 = th[2 * M:2 * M + na], th[2 * M + na:]
            kw = {}
            if initial.actuator_inputs:
                kw = dict(actuator_inputs=initial.actuator_inputs, actuator_gain=g,
                          actuator_poles=np.array([_poles_from_coeffs(u, v) for u, v in zip(a1, a0)]))
            tmp = ModalModel(f=th[:M], zeta=th[M:2 * M], c=np.zeros((ny, M)), b=np.zeros((M, nu)),
                             form=initial.form, **kw)
            R, D = fit_residues(w, A, tmp.f, tmp.zeta, form=initial.form, residual=lay.residual != "none",
                                actuator=tmp, hold_fs=hold_fs)
            c, b = _rank1_split(R)
            if lay.residual == "rank1":
                U, s, Vt = np.linalg.svd(D)
                D = s[0] * np.outer(U[:, 0], Vt[0])
            model = ModalModel(f=tmp.f, zeta=tmp.zeta, c=c, b=b, residual=D if initial.form == "inertance" else None,
                               form=initial.form, **kw)
            stages.append({"stage": "variable projection (poles)", "nfev": sol.nfev, "status": sol.status,
                           "message": sol.message, "cost": float(2 * sol.cost)})
        sol2, x_best = _lm_polish(lay, model, w, A, Wc, free, (zlo, zhi), fit_actuator_poles, max_nfev, tol, bar, hist,
                                  f_bounds=f_bounds)
        stages.append({"stage": "Levenberg-Marquardt (all parameters)", "nfev": sol2.nfev, "status": sol2.status,
                       "message": sol2.message, "cost": float(sol2.cost)})
        model = lay.model(x_best, info={"method": "fit_modal"})
        converged = sol2.status > 0
        message = f"Levenberg-Marquardt: {sol2.message}"
    except KeyboardInterrupt:
        interrupted = True
        converged = False
        message = "interrupted by user (KeyboardInterrupt); best-so-far model returned"
        best = _INTERRUPT_BEST.pop("model", None)
        if best is not None:
            model = best
    finally:
        bar.close()
    final = _weighted_cost(model, w, A, Wc, hold_fs)
    return IdentificationResult(
        model=model.sorted() if not interrupted else model,
        history=np.asarray(hist),
        n_iter=len(hist) - 1,
        wall_time=time.perf_counter() - t0,
        converged=converged,
        message=message,
        method="variable projection + Levenberg-Marquardt" if (varpro and free is None) else "Levenberg-Marquardt",
        info={"stages": stages, "final_error": final},
    )


_INTERRUPT_BEST = {}


def _weighted_cost(model, w, A, Wc, hold_fs=None):
    E = (sampled_frd(model, w, hold_fs) - A) * Wc[None]
    return float(np.sum(E.real**2 + E.imag**2))


class _LMResult:
    def __init__(self, x, cost, nfev, njev, status, message):
        self.x, self.cost, self.nfev, self.njev, self.status, self.message = x, cost, nfev, njev, status, message


def _levenberg_marquardt(fun, fun_jac, x0, lb, ub, max_nfev, tol, on_iter):
    """Levenberg-Marquardt with Marquardt's diagonal scaling, on the normal equations.

    ``fun(x) -> cost``; ``fun_jac(x) -> (cost, JTJ, JTr)`` with ``J`` the
    Jacobian of the real residual vector.  Written out (instead of
    :func:`scipy.optimize.least_squares`) because the modal Jacobian is tall
    (``2 nf ny nu`` rows) and only its small Gram matrix ``Re(d^H d)`` is
    needed, which is ~10x cheaper than scipy's dense SVD/QR per iteration.
    Bounds are handled by projection.  ``status``: 1 gradient, 2 cost, 3 step
    tolerance met; 0 evaluation limit; -1 damping blew up (no decrease).
    """
    x = np.clip(np.asarray(x0, float), lb, ub)
    cost, A, g = fun_jac(x)
    nfev, njev = 1, 1
    on_iter(cost)
    lam = 1e-3
    status, message = 0, f"evaluation limit max_nfev={max_nfev} reached"
    while nfev < max_nfev:
        dA = np.maximum(np.diag(A), 1e-300)
        if np.max(np.abs(g) / np.sqrt(dA)) <= tol * max(np.sqrt(cost), 1e-300):
            status, message = 1, "gradient tolerance satisfied"
            break
        accepted = False
        while nfev < max_nfev:
            try:
                L = np.linalg.cholesky(A + lam * np.diag(dA))
                dx = -sla.cho_solve((L, True), g)
            except np.linalg.LinAlgError:
                lam *= 10
                continue
            x_new = np.clip(x + dx, lb, ub)
            c_new = fun(x_new)
            nfev += 1
            if np.isfinite(c_new) and c_new < cost:
                accepted = True
                break
            lam *= 4
            if lam > 1e16:
                break
        if not accepted:
            if lam > 1e16:
                status, message = -1, "no decrease along the damped Gauss-Newton step (damping exceeded 1e16)"
            break
        step = np.linalg.norm(x_new - x)
        drop = (cost - c_new) / max(cost, 1e-300)
        x, cost = x_new, c_new
        lam = max(lam / 5, 1e-15)
        cost, A, g = fun_jac(x)
        njev += 1
        on_iter(cost)
        if drop <= tol:
            status, message = 2, f"relative cost reduction below tol={tol:g}"
            break
        if step <= tol * (np.linalg.norm(x) + tol):
            status, message = 3, f"relative step below tol={tol:g}"
            break
    return _LMResult(x, cost, nfev, njev, status, message)


def _lm_polish(lay, model, w, A, Wc, free, zeta_bounds, fit_act, max_nfev, tol, bar, hist, f_bounds=None):
    x0 = lay.pack(model)
    fixed = () if fit_act else ("a1", "a0")
    mask = _free_mask(lay, free, default_fixed=("gain",) + fixed)
    if free is None:
        # Remove the modal-weight gauge (5.3.1): per mode hold the largest |b| fixed.
        b = model.b
        for m in range(lay.M):
            j = int(np.argmax(np.abs(b[m])))
            mask[lay.sl["b"].start + m * lay.nu + j] = False
    zs, fs = lay.sl["zeta"], lay.sl["f"]
    lb = np.full(lay.N, -np.inf)
    ub = np.full(lay.N, np.inf)
    lb[zs], ub[zs] = zeta_bounds
    lb[fs] = 1e-12
    if f_bounds is not None:
        lb[fs] = np.maximum(f_bounds[0], 1e-12)
        ub[fs] = f_bounds[1]
    for key in ("a1", "a0"):
        lb[lay.sl[key]] = 1e-12
    x0 = np.clip(x0, lb, ub)
    Wf = Wc[None]

    def full(xf):
        x = x0.copy()
        x[mask] = xf
        return x

    def fun(xf):
        T, _ = lay.evaluate(full(xf), w)
        E = (T - A) * Wf
        return float(np.sum(E.real**2 + E.imag**2))

    def fun_jac(xf):
        x = full(xf)
        T, d = lay.evaluate(x, w, jac=True)
        d = (d[..., mask] * Wf[..., None]).reshape(-1, int(mask.sum()))
        E = ((T - A) * Wf).ravel()
        J = np.vstack([d.real, d.imag])  # real stacking: much faster BLAS than complex d^H d
        r = np.concatenate([E.real, E.imag])
        JTJ = J.T @ J
        JTr = J.T @ r
        _INTERRUPT_BEST["model"] = lay.model(x, info={"method": "fit_modal (interrupted)"})
        return float(np.sum(E.real**2 + E.imag**2)), JTJ, JTr

    def on_iter(cost):
        hist.append(cost)
        bar.update(1)
        bar.set_postfix(stage="all", error=f"{cost:.4g}")

    sol = _levenberg_marquardt(fun, fun_jac, x0[mask], lb[mask], ub[mask], max_nfev, tol, on_iter)
    _INTERRUPT_BEST.pop("model", None)
    return sol, full(sol.x)


# ============================================================ staged (3.5.2)
def fit_staged(
    omega,
    H,
    initial,
    *,
    simo_input=0,
    method="thesis",
    max_iter=(150, 150, 150),
    progress=True,
    **kwargs,
):
    """Staged identification procedure of 3.5.2: SIMO, restricted MIMO, full MIMO.

    1. SIMO: fit the column ``simo_input`` alone -- frequencies, dampings,
       all output weights, that input's weights and residual terms.
    2. Restricted MIMO: all columns; the SIMO parameters are held and only
       the input weights (and residual input terms, actuator gains) of the
       other inputs change.
    3. Full MIMO: all parameters free.

    Parameters
    ----------
    omega, H : data (nf, ny, nu)
    initial : ModalModel
        Starting estimates for all inputs (the other inputs' weights can be
        rough, e.g. ones).
    simo_input : int
        The input used for the SIMO stage.
    method : {'thesis', 'lm'}
        Engine: :func:`fit_thesis`, or :func:`fit_modal` (variable projection
        + Levenberg-Marquardt for the SIMO stage, Levenberg-Marquardt alone
        for the restricted and full MIMO stages, which start from the
        previous stage).
    max_iter : int or 3-tuple
        Iterations (thesis) or function evaluations (lm) per stage.
    **kwargs
        Passed to the engine (e.g. ``zeta_bounds``, ``freq_bounds``).

    Returns
    -------
    IdentificationResult
        Of the final stage; ``info['stages']`` holds all three results.
    """
    if not isinstance(initial, ModalModel):
        raise TypeError("initial must be a ModalModel")
    w, A = _check_data(omega, H, shape=(initial.ny, initial.nu))
    nu = initial.nu
    j0 = int(simo_input)
    if not 0 <= j0 < nu:
        raise ValueError(f"simo_input={simo_input} is not an input index in 0..{nu - 1}")
    if method not in ("thesis", "lm"):
        raise ValueError(f"method must be 'thesis' or 'lm', got {method!r}")
    iters = (max_iter,) * 3 if np.ndim(max_iter) == 0 else tuple(max_iter)
    if len(iters) != 3:
        raise ValueError("max_iter must be an int or a 3-tuple")
    residual = kwargs.pop("residual", "rank1")
    if method == "thesis" and residual == "full":
        residual = "rank1"
    t0 = time.perf_counter()

    def run(data, model, free, n, varpro=False):
        if method == "thesis":
            return fit_thesis(w, data, model, max_iter=n, residual=residual, free=free, progress=progress, **kwargs)
        return fit_modal(w, data, initial=model, residual=residual, free=free, varpro=varpro, max_nfev=n,
                         progress=progress, **kwargs)

    # Stage 1: SIMO (column j0)
    simo0 = initial.select(inputs=[j0])
    r1 = run(A[:, :, [j0]], simo0, None, iters[0], varpro=True)
    m1 = r1.model
    # Stage 2: restricted MIMO
    b = initial.b.copy()
    b[:, j0] = m1.b[:, 0]
    R = initial.residual.copy()
    R[:, j0] = m1.residual[:, 0]
    gain = None if initial.actuator_gain is None else initial.actuator_gain.copy()
    if gain is not None and j0 in initial.actuator_inputs and m1.actuator_inputs:
        gain[initial.actuator_inputs.index(j0)] = m1.actuator_gain[0]
    m2_0 = ModalModel(f=m1.f, zeta=m1.zeta, c=m1.c, b=b, residual=R, form=initial.form,
                      actuator_inputs=initial.actuator_inputs, actuator_gain=gain,
                      actuator_poles=initial.actuator_poles)
    M = initial.n_modes
    bmask = np.ones((M, nu), bool)
    bmask[:, j0] = False
    others = np.ones(nu, bool)
    others[j0] = False
    free2 = {"b": bmask, "c": np.zeros((initial.ny, M), bool), "f": np.zeros(M, bool), "zeta": np.zeros(M, bool)}
    if residual == "rank1":
        free2["br"] = others
        free2["cr"] = np.zeros(initial.ny, bool)
    elif residual == "full":
        rm = np.zeros((initial.ny, nu), bool)
        rm[:, others] = True
        free2["R"] = rm
    if initial.actuator_inputs:
        free2["gain"] = np.array([j != j0 for j in initial.actuator_inputs])
    r2 = run(A, m2_0, free2, iters[1])
    # Stage 3: full MIMO
    r3 = run(A, r2.model, None, iters[2])
    return IdentificationResult(
        model=r3.model,
        history=np.concatenate([r2.history, r3.history[1:]]),
        n_iter=r1.n_iter + r2.n_iter + r3.n_iter,
        wall_time=time.perf_counter() - t0,
        converged=r3.converged,
        message=f"stage 3 (full MIMO): {r3.message}",
        method=f"staged 3.5.2 ({method})",
        info={"stages": {"simo": r1, "restricted_mimo": r2, "full_mimo": r3}, "final_error": r3.final_error},
    )


# ====================================================== modal weights (5.3)
def _attach_terms(base, w, c_attach, alpha):
    Q = modal_factor(w, base.f, base.zeta, base.form)  # (nf, M)
    cx = c_attach
    T = base.frd(w)
    Af = base.actuator_factors(w)
    ca = base.c * alpha[None, :]  # (ny, M)
    Tix = np.einsum("km,im,xm->kix", Q, ca, cx, optimize=True)
    Txj = np.einsum("km,xm,mj->kxj", Q, cx, base.b, optimize=True) * Af[:, None, :]
    Txx = np.einsum("km,xm,ym,m->kxy", Q, cx, cx, alpha, optimize=True)
    return Q, T, Tix, Txj, Txx


def _check_attach(base, c_attach, m_hat):
    if not isinstance(base, ModalModel):
        raise TypeError("base must be a ModalModel")
    cx = np.atleast_2d(np.asarray(c_attach, float))
    cx = as_finite_matrix(cx, name="c_attach", shape=(None, base.n_modes))
    nd = cx.shape[0]
    mh = np.asarray(m_hat, float)
    if mh.ndim == 0:
        mh = mh * np.eye(nd)
    mh = as_finite_matrix(mh, name="m_hat", shape=(nd, nd))
    return cx, mh


def attachment_weights(base, sensor_map):
    """Output weights at the attachment point from the sensor geometry (5.3.3).

    ``c_attach = sensor_map @ base.c``: row ``x`` of ``sensor_map`` (nd x ny)
    combines the sensors into an artificial sensor along direction ``x`` at
    the attachment point (as in the plate-at-the-end-of-the-beam example of
    Chapter 4).

    Returns
    -------
    (nd, M) array
    """
    if not isinstance(base, ModalModel):
        raise TypeError("base must be a ModalModel")
    S = as_finite_matrix(sensor_map, name="sensor_map", shape=(None, base.ny))
    return S @ base.c


def attach_mass_frd(base, omega, c_attach, alpha, m_hat):
    """FRF of the base structure with a known mass attached (Fig. 5.1, 5.3.3).

    ``T_mod = T + T_ix K (I - T_xx K)^-1 T_xj`` with ``K = -m_hat`` and, per
    attachment direction ``x``, ``T_ix = sum_m c_i c_x alpha Q``,
    ``T_xj = sum_m c_x b_j Q`` (times the actuator factor of input ``j``),
    ``T_xx = sum_m c_x c_x alpha Q`` (``b_attach = alpha c_attach``).
    Written with vectorised numpy (batched solve per frequency).

    Parameters
    ----------
    base : ModalModel
        Identified model of the unmodified structure.
    omega : (nf,) array
    c_attach : (nd, M) array
        Output weights of (artificial) sensors at the attachment point, one
        row per direction of motion.
    alpha : (M,) array
        Modal weights.
    m_hat : float or (nd, nd) array
        Attached mass (scalar: the same in every direction).

    Returns
    -------
    (nf, ny, nu) complex array
    """
    w = as_frequency_grid(omega)
    cx, mh = _check_attach(base, c_attach, m_hat)
    a = np.atleast_1d(np.asarray(alpha, float))
    if a.shape != (base.n_modes,) or not np.all(np.isfinite(a)):
        raise ValueError(f"alpha must hold {base.n_modes} finite modal weights, got shape {a.shape}")
    _, T, Tix, Txj, Txx = _attach_terms(base, w, cx, a)
    K = -mh
    nd = cx.shape[0]
    S = np.eye(nd)[None] - Txx @ K[None]
    _check_nonsingular(S)
    return T + Tix @ K[None] @ np.linalg.solve(S, Txj)


def _check_nonsingular(S):
    c = np.linalg.cond(S)
    if not np.all(np.isfinite(c)) or np.max(c) > 1e14:
        k = int(np.argmax(np.where(np.isfinite(c), c, np.inf)))
        raise ValueError(f"singular term I - T_xx(-m_hat) at frequency index {k} in the mass-attachment LFT")


def _alpha_from_frequencies(base, cx, mh, f_mod, free):
    """Modal weights whose mass-loaded undamped frequencies equal ``f_mod`` (5.3.3).

    Modes not in ``free`` keep ``alpha = 1``.
    """
    M = base.n_modes
    G = cx.T @ mh @ cx  # (M, M): C_x^T m_hat C_x
    Om2 = np.diag(base.f**2)
    o = np.argsort(base.f)
    # first-order start, mode by mode: f_mod^2 = f^2 / (1 + alpha G_mm)
    g = np.maximum(np.diag(G), 1e-300)
    fm = np.empty(M)
    fm[o] = f_mod
    a_start = np.clip((base.f**2 / fm**2 - 1) / g, 1e-8 / g, None)
    a_start[~free] = 1.0
    if not np.any(free):
        return a_start

    def alpha_of(la):
        a = np.ones(M)
        a[free] = np.exp(la)
        return a

    def resid(la):
        Ma = np.eye(M) + alpha_of(la)[:, None] * G
        ev = np.sort(np.real(sla.eigvals(Om2, Ma)))
        return np.sqrt(np.clip(ev, 0, None)) / f_mod - 1

    sol = least_squares(resid, np.log(a_start[free]), method="trf", xtol=1e-14, ftol=1e-14, gtol=1e-14,
                        max_nfev=200)
    return alpha_of(sol.x)


@dataclass
class ModalWeightResult:
    """Outcome of :func:`identify_modal_weights`.

    Attributes
    ----------
    alpha : (M,) array
        Modal weights ``alpha^(m)`` (5.3.3).
    converged : bool
    message : str
    error : float
        ``sum |T_mod - H_mod|^2`` of the fit.
    error_unmodified : float
        Same error for the base model without the mass (what the mass
        explains is the difference).
    n_iter : int
    wall_time : float
    identifiable : (M,) bool array
        Modes whose ``alpha`` was fitted (the others were held, see
        ``shift_tol``).
    """

    alpha: np.ndarray
    converged: bool
    message: str
    error: float
    error_unmodified: float
    n_iter: int
    wall_time: float
    identifiable: np.ndarray = None

    @property
    def relative_error(self):
        """``error / error_unmodified``."""
        return self.error / self.error_unmodified if self.error_unmodified > 0 else np.inf


def identify_modal_weights(
    base,
    omega,
    H_modified,
    c_attach,
    m_hat,
    *,
    alpha0=None,
    f_modified=None,
    shift_tol=1e-4,
    fixed_modes=None,
    max_nfev=200,
    max_relative_error=0.1,
    strict=False,
    progress=True,
):
    """Partial identification of the modal weights ``alpha^(m)`` (5.3.3, Fig. 5.1).

    The base model is held fixed; ``alpha`` (one per mode, with
    ``b_attach = alpha c_attach``) is fitted by trust-region least squares
    (analytic Jacobian) so that :func:`attach_mass_frd` matches the measured
    FRF of the structure with the known mass ``m_hat`` attached.

    Starting values (without ``alpha0``): the natural frequencies of the
    modified structure are identified from ``H_modified`` (:func:`fit_modal`,
    or given as ``f_modified``), and ``alpha`` is chosen so that the
    undamped modal equations with the attached mass,
    ``(I + diag(alpha) C_x^T m_hat C_x) q'' + diag(f^2) q = 0``, have those
    frequencies (modes paired in frequency order; the attached mass only
    lowers frequencies).  This start is needed: for lightly damped modes the
    frequency shifts are many half-power bandwidths, and the FRF error is
    far from convex in ``alpha`` (a first-order small-mass start fails on
    Table 5.1's Structure I).  Physically ``alpha = 1/s^2 > 0`` when
    ``c = s phi`` for mass-normalised modes ``phi``, so ``alpha`` is
    searched as ``log alpha`` in that step.

    The fit is *converged* if the optimiser met a tolerance and the fitted
    error is below ``max_relative_error`` times the error of the unmodified
    base model (i.e. the mass effect is explained).  Otherwise a
    ``RuntimeWarning`` is issued, or a ``RuntimeError`` raised if ``strict``.

    Parameters
    ----------
    base : ModalModel
        Identified model of the unmodified structure.
    omega : (nf,) array
    H_modified : (nf, ny, nu) array
        Measured FRF with the mass attached.
    c_attach : (nd, M) array
        Attachment-point output weights per direction (from the sensor
        geometry, or rows of ``base.c`` if a sensor sits there).
    m_hat : float or (nd, nd) array
        The known attached mass.
    alpha0 : (M,) array, optional
        Starting modal weights.
    f_modified : (M,) array, optional
        Natural frequencies of the modified structure (else identified).
    shift_tol : float
        Modes whose natural frequency moved by less than this fraction (or
        with ``c_attach`` zero) are not identifiable from the experiment
        (e.g. torsional modes under a mass at the centre, 5.3.3); their
        ``alpha`` is held at 1 (or ``alpha0``) and flagged in
        ``result.identifiable``.
    fixed_modes : sequence of int, optional
        Further modes whose ``alpha`` is held.
    max_relative_error : float
        Convergence requires ``error <= max_relative_error * error_unmodified``.
    strict : bool
        Raise ``RuntimeError`` instead of warning when not converged.

    Returns
    -------
    ModalWeightResult
    """
    t0 = time.perf_counter()
    cx, mh = _check_attach(base, c_attach, m_hat)
    w, Hm = _check_data(omega, H_modified, shape=(base.ny, base.nu), name="H_modified")
    M = base.n_modes
    if 2 * w.size * base.ny * base.nu < M:
        raise ValueError(f"more modal weights ({M}) than real data points")
    K = -mh
    nd = cx.shape[0]
    T = base.frd(w)
    err_unmod = float(np.sum(np.abs(T - Hm) ** 2))
    Q = modal_factor(w, base.f, base.zeta, base.form)
    Af = base.actuator_factors(w)
    Txj = np.einsum("km,xm,mj->kxj", Q, cx, base.b, optimize=True) * Af[:, None, :]
    # dT_ix/dalpha_m = Q_m c_im c_xm ; dT_xx/dalpha_m = Q_m c_xm c_ym
    Pix = np.einsum("km,im,xm->mkix", Q, base.c, cx, optimize=True)
    Pxx = np.einsum("km,xm,ym->mkxy", Q, cx, cx, optimize=True)
    g = np.einsum("xm,xy,ym->m", cx, mh, cx)
    free = np.abs(g) > 1e-12 * np.max(np.abs(g)) if np.any(g != 0) else np.zeros(M, bool)
    if alpha0 is None:
        if f_modified is None:
            fm = fit_modal(w, Hm, M, form=base.form, residual="full" if base.form == "inertance" else "none",
                           actuator_inputs=base.actuator_inputs, actuator_poles=base.actuator_poles,
                           actuator_gain=base.actuator_gain, allow_unstable=True, progress=False).model.f
        else:
            fm = np.atleast_1d(np.asarray(f_modified, float))
            if fm.shape != (M,) or not np.all(np.isfinite(fm)) or np.any(fm <= 0):
                raise ValueError(f"f_modified must hold {M} positive finite frequencies")
        fm = np.sort(fm)
        shift = np.empty(M)
        shift[np.argsort(base.f)] = np.abs(1 - fm / np.sort(base.f))
        free &= shift >= shift_tol
        a0 = _alpha_from_frequencies(base, cx, mh, fm, free)
    else:
        a0 = np.atleast_1d(np.asarray(alpha0, float))
        if a0.shape != (M,) or not np.all(np.isfinite(a0)):
            raise ValueError(f"alpha0 must hold {M} finite modal weights")
    if fixed_modes is not None:
        free[np.asarray(fixed_modes, int)] = False
    if not np.any(free):
        raise ValueError("no modal weight is identifiable: the attached mass does not load any mode "
                         "(c_attach is zero or no natural frequency moved)")
    bar = tqdm(total=max_nfev, desc="modal weights", disable=not progress, leave=False)
    hist = []

    idx = np.flatnonzero(free)

    def full_alpha(af):
        a = a0.copy()
        a[idx] = af
        return a

    def parts(a):
        a = full_alpha(a)
        Tix = np.einsum("mkix,m->kix", Pix, a)
        Txx = np.einsum("mkxy,m->kxy", Pxx, a)
        S = np.eye(nd)[None] - Txx @ K[None]
        Sinv_Txj = np.linalg.solve(S, Txj)
        return Tix, Txx, S, Sinv_Txj

    def fun(a):
        Tix, _, S, SiT = parts(a)
        E = T + Tix @ K[None] @ SiT - Hm
        return np.concatenate([E.real.ravel(), E.imag.ravel()])

    def jac(a):
        Tix, _, S, SiT = parts(a)
        L = Tix @ K[None]  # (nf, ny, nd)
        LSi = np.linalg.solve(np.swapaxes(S, 1, 2), np.swapaxes(L, 1, 2))
        LSi = np.swapaxes(LSi, 1, 2)  # L S^-1
        J = np.empty((w.size, base.ny, base.nu, idx.size), complex)
        for n, m in enumerate(idx):
            J[..., n] = Pix[m] @ K[None] @ SiT + LSi @ (Pxx[m] @ K[None]) @ SiT
        bar.update(1)
        r = fun(a)
        hist.append(float(r @ r))
        bar.set_postfix(error=f"{hist[-1]:.4g}")
        return np.vstack([J.real.reshape(-1, idx.size), J.imag.reshape(-1, idx.size)])

    try:
        sol = least_squares(fun, a0[idx], jac=jac, method="trf", x_scale="jac", ftol=1e-14, xtol=1e-14,
                            gtol=1e-14, max_nfev=max_nfev)
        alpha, status, msg, nfev = sol.x, sol.status, sol.message, sol.nfev
    except KeyboardInterrupt:
        alpha, status, msg, nfev = a0[idx], -2, "interrupted by user (KeyboardInterrupt)", 0
    except np.linalg.LinAlgError as exc:
        alpha, status, msg, nfev = a0[idx], -3, f"singular term I - T_xx(-m_hat) during the fit ({exc})", 0
    finally:
        bar.close()
    r = fun(alpha)
    alpha = full_alpha(alpha)
    err = float(r @ r)
    ok = status > 0 and np.all(np.isfinite(alpha)) and err <= max_relative_error * err_unmod
    message = f"least_squares: {msg}; error {err:.4g} vs {err_unmod:.4g} without the mass model"
    if not ok:
        message = "modal-weight fit did NOT converge: " + message
        if strict:
            raise RuntimeError(message)
        warnings.warn(message, RuntimeWarning, stacklevel=2)
    return ModalWeightResult(alpha=alpha, converged=bool(ok), message=message, error=err,
                             error_unmodified=err_unmod, n_iter=len(hist), wall_time=time.perf_counter() - t0,
                             identifiable=free.copy())


# =========================================================== benchmarks (3.3)
def thesis_benchmarks():
    """Thesis values of the benchmark problems of 3.3 (Tables 3.1 and 3.2).

    Returns a dict with keys ``'table_3_1'`` and ``'table_3_2'``; every
    number is copied from the thesis text ("thesis values").  Units: rad/s,
    damping as a fraction of critical (the tables print percent).

    Notes
    -----
    Table 3.2's damping row is printed under the header "Damping (%)" as
    0.010 (exact), 0.100 (initial), 0.011 / 0.010 (final); the printed
    numbers are kept as ``damping_printed``.  Read literally they are
    percent (zeta = 1e-4); read as fractions they are zeta = 1 %.
    :func:`benchmark_problem` uses the fraction reading by default because
    the thesis's own algorithm (:func:`fit_thesis`), run from the Table 3.2
    initial estimates, then ends near the thesis's final column (zeta ~
    1.1 % and 1.0 %, c = 0.90 / -0.24, b = 0.51 / -15.08 after 600
    iterations), while on the literal reading it stalls at once; both
    readings are available.  The thesis does not state the frequency grids;
    :func:`benchmark_problem` documents the grid chosen here.
    """
    return {
        "table_3_1": {
            "source": "thesis Table 3.1 (3.3.1), SISO single mode",
            "exact": {"f": 18.8496, "zeta": 0.0166667, "gain": 1.0},
            "initial": {"f": 18.00, "zeta": 0.140, "gain": 0.30},
            "final_uncorrupted": {"f": 18.850, "zeta": 0.01714, "gain": 1.028},
            "final_corrupted": {"f": 18.868, "zeta": 0.01810, "gain": 1.166},
            "initial_error": {"uncorrupted": 916.4, "corrupted": 1231.1},
            "final_error": {"uncorrupted": 0.367, "corrupted": 237.69},
            "minimum_possible_error": {"uncorrupted": 0.0, "corrupted": 228.7},
            "iterations": 150,
            "time_s": 60,
            "noise": "normal, zero mean, variance = 5% of the peak response amplitude, on real and imaginary parts",
        },
        "table_3_2": {
            "source": "thesis Table 3.2 (3.3.2), 2 inputs, 2 outputs, 2 modes, noise free",
            "exact": {"c": [[0.80, 0.10], [-0.20, -1.00]], "b": [[1.00, 0.50], [1.00, -15.00]],
                      "f": [18.85, 37.70], "damping_printed": [0.010, 0.010]},
            "initial": {"c": [[1e-4, 1e-4], [1e-4, 1e-4]], "b": [[1.0, 1.0], [1.0, 1.0]],
                        "f": [18.00, 37.00], "damping_printed": [0.100, 0.100]},
            "final": {"c": [[0.853, 0.099], [-0.206, -0.998]], "b": [[1.00, 0.484], [1.00, -15.02]],
                      "f": [18.85, 37.70], "damping_printed": [0.011, 0.010]},
            "damping_header": "Damping (%)",
            "iterations": 150,
            "time_s": 150,
            "layout": "c[i, m]: sensor i, mode m; b[m, j]: mode m, actuator j",
        },
    }


def benchmark_problem(name, seed=0, damping_reading="fraction"):
    """Synthetic data for a benchmark of 3.3, with the thesis's exact and initial models.

    Parameters
    ----------
    name : {'table_3_1_uncorrupted', 'table_3_1_corrupted', 'table_3_2'}
    seed : int
        Seed of the noise generator (corrupted case).
    damping_reading : {'fraction', 'percent'}
        Table 3.2 only: read its printed dampings (0.010, 0.100) as fractions
        (zeta = 1 %, default) or literally as percent (zeta = 1e-4); see
        :func:`thesis_benchmarks`.

    Returns
    -------
    dict with ``omega``, ``H``, ``H_exact``, ``exact`` and ``initial``
    (ModalModel, inertance, no residual) and ``thesis`` (the table values).

    Notes
    -----
    Decisions (the thesis gives no grid): the grid is ``w_k = 2 pi k / 3``,
    ``k = 1..75`` (1/3 Hz steps up to 25 Hz).  On it the uncorrupted
    Table 3.1 initial error is 922.5 (thesis 916.4) and the expected minimum
    error of the corrupted case is ``2 K sigma^2 = 225`` (thesis 228.7).
    The 5 % noise is normal with variance ``0.05 * max|H|`` on real and
    imaginary parts separately (3.3.1).  The SISO gain is split as
    ``c = gain``, ``b = 1``.
    """
    tb = thesis_benchmarks()
    omega = 2 * np.pi * np.arange(1, 76) / 3.0
    if name in ("table_3_1_uncorrupted", "table_3_1_corrupted"):
        t = tb["table_3_1"]
        ex, ini = t["exact"], t["initial"]
        exact = ModalModel(f=[ex["f"]], zeta=[ex["zeta"]], c=[[ex["gain"]]], b=[[1.0]])
        initial = ModalModel(f=[ini["f"]], zeta=[ini["zeta"]], c=[[ini["gain"]]], b=[[1.0]])
    elif name == "table_3_2":
        t = tb["table_3_2"]
        ex, ini = t["exact"], t["initial"]
        if damping_reading not in ("fraction", "percent"):
            raise ValueError(f"damping_reading must be 'fraction' or 'percent', got {damping_reading!r}")
        scale = 1.0 if damping_reading == "fraction" else 0.01
        exact = ModalModel(f=ex["f"], zeta=np.multiply(ex["damping_printed"], scale), c=ex["c"], b=ex["b"])
        initial = ModalModel(f=ini["f"], zeta=np.multiply(ini["damping_printed"], scale), c=ini["c"], b=ini["b"])
    else:
        raise ValueError(f"unknown benchmark {name!r}; choose table_3_1_uncorrupted, table_3_1_corrupted, table_3_2")
    H0 = exact.frd(omega)
    H = H0.copy()
    if name == "table_3_1_corrupted":
        rng = np.random.default_rng(seed)
        sigma = np.sqrt(0.05 * np.max(np.abs(H0)))
        H = H0 + sigma * (rng.standard_normal(H0.shape) + 1j * rng.standard_normal(H0.shape))
    return {"omega": omega, "H": H, "H_exact": H0, "exact": exact, "initial": initial, "thesis": t}


def run_benchmark(name, method="thesis", max_iter=150, seed=0, damping_reading="fraction", progress=False):
    """Run one 3.3 benchmark from the thesis's initial estimates and summarise it.

    Parameters
    ----------
    name : str
        See :func:`benchmark_problem`.
    method : {'thesis', 'best'}
        :func:`fit_thesis` (``max_iter`` iterations) or :func:`fit_modal`.

    Returns
    -------
    dict
        ``result`` (IdentificationResult), ``model`` (normalised to actuator
        1 weights = 1 as in Table 3.2), ``initial_error``, ``final_error``,
        ``noise_floor`` (error of the exact model), ``iterations``,
        ``wall_time`` and ``problem``.
    """
    P = benchmark_problem(name, seed=seed, damping_reading=damping_reading)
    w, H = P["omega"], P["H"]
    if method == "thesis":
        res = fit_thesis(w, H, P["initial"], residual="none", max_iter=max_iter, progress=progress)
    elif method == "best":
        res = fit_modal(w, H, initial=P["initial"], residual="none", progress=progress)
    else:
        raise ValueError(f"method must be 'thesis' or 'best', got {method!r}")
    model, _ = res.model.normalized(input=0)
    return {"result": res, "model": model, "initial_error": res.initial_error, "final_error": res.final_error,
            "noise_floor": total_error(P["exact"], w, H), "iterations": res.n_iter, "wall_time": res.wall_time,
            "problem": P}


def window_relative_errors(model, omega, H, band, hold_fs=None):
    """Per-channel fit error in a frequency window, relative to the data there (3.5.4).

    ``e_ij = sum_k |T_ij(w_k) - H_ij(w_k)|^2 / sum_k |H_ij(w_k)|^2`` over the
    frequencies ``band[0] <= w_k <= band[1]``: the channel error of eq. 3.5
    restricted to a window and normalised by the channel's data energy in it.
    Used for Figs. 3.11 / 3.12 (which channels a wrong closely spaced pair
    fits and which it does not).

    Parameters
    ----------
    model : ModalModel
    omega : (nf,) array
        Measured frequencies, rad/s, strictly increasing.
    H : (nf, ny, nu) complex array
        Measured FRFs.
    band : (float, float)
        Window ``(low, high)`` in rad/s (inclusive).
    hold_fs : float, optional
        Zero-order-hold sample rate of the measurement (:func:`sampled_frd`).

    Returns
    -------
    (ny, nu) array
    """
    w, H = _check_data(omega, H)
    b = np.asarray(band, dtype=float).reshape(-1)
    if b.size != 2 or not (np.all(np.isfinite(b)) and b[0] < b[1]):
        raise ValueError(f"band must be two finite frequencies (low < high) in rad/s, got {band!r}")
    win = (w >= b[0]) & (w <= b[1])
    if not np.any(win):
        raise ValueError(f"no measured frequency inside the band {band!r}")
    Hw = H[win]
    energy = np.sum(np.abs(Hw) ** 2, axis=0)
    if np.any(energy == 0):
        raise ValueError("a channel has zero data in the band: its relative error is undefined")
    E = sampled_frd(model, w[win], hold_fs) - Hw
    return np.sum(np.abs(E) ** 2, axis=0) / energy
