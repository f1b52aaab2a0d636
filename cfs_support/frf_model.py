"""The modal forward model: what a modal model predicts a measurement to be (thesis 3.1-3.2, 3.4.4, 5.1).

One reader's question: *given a modal model (eq. 3.1 / 5.1, with the
actuator factor of eq. 5.2), what FRF does an experiment measure, and how
far is it from the data?*

* the channel errors ``f_ij`` of eq. 3.5 and the scalar error ``||F||_1``
  (:func:`channel_errors`, :func:`total_error`), the RMS sum over channels
  of Fig. 3.9 (:func:`rms_response`) and the windowed relative errors of
  Figs. 3.11/3.12 (:func:`window_relative_errors`);
* the sampled-data (zero-order-hold) measurement of 3.4.4:
  :func:`zoh_factor`, :func:`hold_period`, :func:`sampled_frd` (first order
  in the hold), :func:`sampled_inertance_basis` (exact hold per mode),
  :func:`hold_terms`;
* the actuator factor of eq. 5.2 in the coefficients the fitters iterate
  (:func:`actuator_coefficients`, :func:`poles_from_coefficients`,
  :func:`actuator_terms`, :func:`zoh_actuator_terms`,
  :func:`zoh_inertance_fraction`);
* the linear basis of the residues at fixed poles (:func:`modal_basis`,
  :func:`high_frequency_fraction`) and the parameter vector of eq. 3.4 with
  the model's analytic derivatives (:class:`ModalParameterLayout`,
  :func:`free_parameter_mask`), on which the fitters of
  :mod:`cfs_support.identification` iterate.

The continuous FRF itself is :meth:`cfs_support.modal.ModalModel.frd`.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike

from .modal import ModalModel, modal_factor, modal_factor_on_grid, modal_sum
from .validation import as_comparison_pair, as_frd_array, as_frd_data, as_frequency_grid

__all__ = [
    "channel_errors",
    "total_error",
    "rms_response",
    "inverse_rms_weight",
    "input_relative_errors",
    "relative_misfit",
    "relative_total_error",
    "relative_error_power",
    "window_relative_errors",
    "hold_period",
    "zoh_factor",
    "zoh_inertance_fraction",
    "zoh_actuator_terms",
    "actuator_coefficients",
    "poles_from_coefficients",
    "actuator_terms",
    "high_frequency_fraction",
    "sampled_frd",
    "hold_terms",
    "sampled_inertance_basis",
    "modal_basis",
    "ModalParameterLayout",
    "free_parameter_mask",
]


# ============================================================ errors (3.2)
def channel_errors(model: ModalModel, omega: ArrayLike, H: ArrayLike, hold_fs: float | None = None) -> np.ndarray:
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
    w, A = as_frd_data(omega, H, shape=(model.ny, model.nu))
    E = sampled_frd(model, w, hold_fs) - A
    return np.sum(E.real**2 + E.imag**2, axis=0)


def total_error(model: ModalModel, omega: ArrayLike, H: ArrayLike, hold_fs: float | None = None) -> float:
    """Scalar error ``||F||_1 = sum_ij f_ij`` used by the thesis's line search (3.2.2).

    Parameters
    ----------
    model, omega, H, hold_fs
        As :func:`channel_errors`.

    Returns
    -------
    float
    """
    return float(channel_errors(model, omega, H, hold_fs=hold_fs).sum())


def rms_response(H: ArrayLike) -> np.ndarray:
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


def inverse_rms_weight(H: ArrayLike) -> np.ndarray:
    """Per-channel fit weights ``1 / RMS_k |H_ij(w_k)|`` (3.4.4, 6.4).

    Weighting each channel of a fit by the inverse of its RMS magnitude over
    the frequencies makes channels of very different size count alike in the
    error of eq. 3.5: the nominal model of Chapter 6 is fitted to voice-coil
    columns (force input) and a proof-mass column (displacement input, much
    larger numbers) together, "columns weighted by their RMS".

    Parameters
    ----------
    H : (nf, ny, nu) array
        Measured FRF.

    Returns
    -------
    (ny, nu) array
        ``1 / sqrt(mean_k |H_ij(w_k)|^2)``, for the ``weight`` argument of
        :func:`cfs_support.identification.fit_modal`.

    Raises
    ------
    ValueError
        Not FRF data, or a channel that is identically zero (no weight).
    """
    A = as_frd_array(H)
    rms = np.sqrt(np.mean(np.abs(A) ** 2, axis=0))
    if np.any(rms == 0):
        raise ValueError("a channel of H is identically zero: its inverse-RMS weight is undefined")
    return 1.0 / rms


def input_relative_errors(model: ModalModel, omega: ArrayLike, H: ArrayLike) -> np.ndarray:
    """Relative error of a model per input column, ``||T_:j - gamma_:j|| / ||gamma_:j||`` (3.4.4).

    The 2-norm over all frequencies and outputs of the misfit of one input
    column (one excitation of the modal test), relative to the data of that
    column: one number per actuator, e.g. per voice coil and proof mass of
    the nominal model of 6.4.

    Parameters
    ----------
    model : ModalModel
    omega : (nf,) array
    H : (nf, ny, nu) array
        Measured FRF.

    Returns
    -------
    (nu,) array

    Raises
    ------
    ValueError
        Data that do not match the grid or the model's channels, or an input
        column that is identically zero.
    """
    w, A = as_frd_data(omega, H, shape=(model.ny, model.nu))
    scale = np.linalg.norm(A, axis=(0, 1))
    if np.any(scale == 0):
        raise ValueError("an input column of H is identically zero: its relative error is undefined")
    E = model.frd(w) - A
    return np.linalg.norm(E, axis=(0, 1)) / scale


def relative_misfit(model: ModalModel, omega: ArrayLike, H: ArrayLike) -> np.ndarray:
    """Pointwise relative misfit ``|T_ij(w_k) - gamma_ij(w_k)| / |gamma_ij(w_k)|`` of a model (3.4.4).

    Every frequency and channel on its own, so the median and the largest
    misfit (e.g. at an anti-resonance, where the data are small) can be
    read off.

    Parameters
    ----------
    model : ModalModel
    omega : (nf,) array
    H : (nf, ny, nu) array
        Measured FRF, no zero entries.

    Returns
    -------
    (nf, ny, nu) array

    Raises
    ------
    ValueError
        Data that do not match the grid or the model's channels, or a zero
        data value.
    """
    w, A = as_frd_data(omega, H, shape=(model.ny, model.nu))
    mag = np.abs(A)
    if np.any(mag == 0):
        raise ValueError("H has zero entries: the relative misfit is undefined there")
    return np.abs(model.frd(w) - A) / mag


def relative_total_error(model: ModalModel, omega: ArrayLike, H: ArrayLike, hold_fs: float | None = None) -> float:
    """The error of eq. 3.5 relative to the data, ``sum |T - gamma|^2 / sum |gamma|^2`` (3.4.4).

    :func:`total_error` divided by the energy of the data over all
    frequencies and channels: a fit at the noise level gives about the
    noise power (e.g. ``noise^2`` for relative sensor noise).

    Parameters
    ----------
    model : ModalModel
    omega : (nf,) array
    H : (nf, ny, nu) array
        Measured FRF.
    hold_fs : float, optional
        As in :func:`total_error`.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        Bad data (see :func:`total_error`), or data identically zero.
    """
    energy = float(np.sum(np.abs(np.asarray(H)) ** 2))
    if energy == 0:
        raise ValueError("H is identically zero: a relative error is undefined")
    return total_error(model, omega, H, hold_fs=hold_fs) / energy


def relative_error_power(H_model: ArrayLike, H: ArrayLike) -> float:
    """``sum |H_model - H|^2 / sum |H|^2`` over all frequencies and channels (3.4.4).

    The relative error power of any model's FRF (e.g. a state-space model
    through the exact hold, :func:`cfs_support.experiment.exact_frf`)
    against data; for relative sensor noise of level ``sigma`` averaged
    ``n`` times, a perfect model gives about ``sigma^2 / n``.

    Parameters
    ----------
    H_model, H : array_like
        Same shape.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        Shapes that differ, or ``H`` identically zero.
    """
    Hm, A = as_comparison_pair(H_model, H, what="FRFs", reference="H")
    energy = np.sum(np.abs(A) ** 2)
    return float(np.sum(np.abs(Hm - A) ** 2) / energy)


def window_relative_errors(model: ModalModel, omega: ArrayLike, H: ArrayLike, band: tuple[float, float],
                           hold_fs: float | None = None) -> np.ndarray:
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
    w, H = as_frd_data(omega, H)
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


# ===================================================== actuator factor (5.2)
def actuator_coefficients(model: ModalModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Actuator gains and denominator coefficients of eq. 5.2.

    Parameters
    ----------
    model : ModalModel

    Returns
    -------
    gain, a1, a0 : (n_act,) arrays
        ``m_j``, ``a1 = p1 + p2`` and ``a0 = p1 p2`` per actuator input (empty
        without actuators).
    """
    if not model.actuator_inputs:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    p = np.asarray(model.actuator_poles, complex)
    return (np.asarray(model.actuator_gain, float), np.real(p[:, 0] + p[:, 1]), np.real(p[:, 0] * p[:, 1]))


def poles_from_coefficients(a1: float, a0: float) -> np.ndarray:
    """Actuator poles ``(p1, p2)`` with ``(s+p1)(s+p2) = s^2 + a1 s + a0`` (eq. 5.2).

    Parameters
    ----------
    a1, a0 : float

    Returns
    -------
    (2,) array
        Real if the discriminant is non-negative, else complex.
    """
    d = np.sqrt(complex(a1 * a1 - 4 * a0))
    p = np.array([(a1 - d) / 2, (a1 + d) / 2])
    return p.real if abs(d.imag) == 0 else p


def actuator_terms(w: np.ndarray, g: float, a1: float, a0: float
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Actuator factor ``g (-w^2) / ((jw)^2 + a1 jw + a0)`` of eq. 5.2 and its derivatives.

    Parameters
    ----------
    w : (nf,) array
        Frequencies, rad/s.
    g, a1, a0 : float
        Gain ``m_j`` and denominator coefficients.

    Returns
    -------
    A, dA_dg, dA_da1, dA_da0 : (nf,) complex arrays
    """
    s = 1j * w
    den = s * s + a1 * s + a0
    A1 = s * s / den
    A = g * A1
    return A, A1, -A * s / den, -A / den


# ============================================ sampled-data (ZOH) measurement
def hold_period(hold_fs: float | None, w: np.ndarray | None = None) -> float | None:
    """Sampling period ``T = 1/hold_fs`` of a zero-order hold, validated (3.4.4).

    Parameters
    ----------
    hold_fs : float or None
        Sampling rate in Hz; ``None`` means a continuous measurement.
    w : (nf,) array, optional
        Frequencies (rad/s) that must lie below the Nyquist frequency.

    Returns
    -------
    float or None

    Raises
    ------
    ValueError
        ``hold_fs`` not a positive number, or ``w`` reaching the Nyquist
        frequency ``pi hold_fs``.
    """
    if hold_fs is None:
        return None
    if isinstance(hold_fs, bool) or not np.isscalar(hold_fs) or not np.isfinite(hold_fs) or hold_fs <= 0:
        raise ValueError(f"hold_fs must be a positive sampling rate in Hz (or None), got {hold_fs!r}")
    if w is not None and np.max(w) >= np.pi * hold_fs:
        raise ValueError(f"frequencies up to {np.max(w):.4g} rad/s reach the Nyquist frequency "
                         f"{np.pi * hold_fs:.4g} rad/s of hold_fs={hold_fs} Hz")
    return 1.0 / float(hold_fs)


def zoh_factor(omega: ArrayLike, hold_fs: float) -> np.ndarray:
    """Frequency response of the zero-order hold, ``Z(w) = (1 - exp(-j w T)) / (j w T)``.

    ``T = 1/hold_fs``; ``Z = exp(-j w T/2) sinc(w T/2)``: the half-sample
    delay of a D/A converter that holds each sample (3.4.4).

    Parameters
    ----------
    omega : (nf,) array_like
        Frequencies, rad/s.
    hold_fs : float
        Sampling rate, Hz.

    Returns
    -------
    (nf,) complex array
    """
    w = as_frequency_grid(omega)
    T = hold_period(hold_fs, w)
    x = w * T
    return -np.expm1(-1j * x) / (1j * x)


def zoh_inertance_fraction(w: np.ndarray, a1: float, a0: float, T: float) -> np.ndarray:
    """Exact ZOH-sampled FRF of ``s^2 / (s^2 + a1 s + a0)`` (unit gain) at ``z = exp(j w T)``.

    Controllable realisation ``[[0, 1], [-a0, -a1]], [0, 1]^T, [-a0, -a1], 1``
    discretised with the matrix exponential of the augmented matrix
    (exact for a held input, also for repeated poles).  It is both the
    unit-gain actuator factor of eq. 5.2 and the inertance fraction of one
    mode (``a1 = 2 zeta f``, ``a0 = f^2``) as a sampled-data experiment
    measures them.

    Parameters
    ----------
    w : (nf,) array
        Frequencies, rad/s.
    a1, a0 : float
        Denominator coefficients.
    T : float
        Hold period, s.

    Returns
    -------
    (nf,) complex array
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


def zoh_actuator_terms(w: np.ndarray, g: float, a1: float, a0: float, T: float
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """ZOH-sampled actuator factor ``g s^2/((s+p1)(s+p2))`` and its derivatives wrt g, a1, a0.

    The derivatives wrt ``a1``, ``a0`` are central differences (relative
    step 1e-6) of the closed-form 2-state discretisation
    (:func:`zoh_inertance_fraction`); analytic ones would need the derivative
    of a matrix exponential.

    Parameters
    ----------
    w : (nf,) array
    g, a1, a0 : float
    T : float
        Hold period, s.

    Returns
    -------
    A, dA_dg, dA_da1, dA_da0 : (nf,) complex arrays
    """
    A1 = zoh_inertance_fraction(w, a1, a0, T)
    h1 = 1e-6 * max(abs(a1), 1e-6)
    h0 = 1e-6 * max(abs(a0), 1e-6)
    dA1 = g * (zoh_inertance_fraction(w, a1 + h1, a0, T) - zoh_inertance_fraction(w, a1 - h1, a0, T)) / (2 * h1)
    dA0 = g * (zoh_inertance_fraction(w, a1, a0 + h0, T) - zoh_inertance_fraction(w, a1, a0 - h0, T)) / (2 * h0)
    return g * A1, A1, dA1, dA0


def high_frequency_fraction(form: str) -> float:
    """High-frequency limit of the modal fraction ``Q`` (1 for inertance, else 0).

    Parameters
    ----------
    form : {'inertance', 'mobility', 'receptance'}

    Returns
    -------
    float
    """
    return 1.0 if form == "inertance" else 0.0


def sampled_frd(model: ModalModel, omega: ArrayLike, hold_fs: float | None = None) -> np.ndarray:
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
    T = hold_period(hold_fs, w)
    if T is None:
        return model.frd(w)
    Z = zoh_factor(w, hold_fs)
    A = model.actuator_factors(w)
    K = 1.0 - Z[:, None] * A
    g, a1, a0 = actuator_coefficients(model)
    for k, j in enumerate(model.actuator_inputs):
        K[:, j] = zoh_actuator_terms(w, g[k], a1[k], a0[k], T)[0] - Z * A[:, j]
    Q = modal_factor(w, model.f, model.zeta, model.form)
    S = modal_sum(Q, model.c, model.b) + model.residual[None]
    Sinf = high_frequency_fraction(model.form) * (model.c @ model.b) + model.residual
    return Z[:, None, None] * S * A[:, None, :] + K[:, None, :] * Sinf[None]


def hold_terms(model: ModalModel, omega: np.ndarray, hold_fs: float) -> tuple[np.ndarray, np.ndarray]:
    """``Z`` and ``K_j = A_j^ZOH - Z A_j`` of :func:`sampled_frd` for the inputs of ``model``.

    The measured FRF of column ``j`` is ``Z S_j A_j + K_j S_j^inf``.

    Parameters
    ----------
    model : ModalModel
        Supplies the actuator factors (eq. 5.2); ``A_j = 1`` for other inputs.
    omega : (nf,) array
        Frequencies, rad/s.
    hold_fs : float
        Sampling rate of the hold, Hz.

    Returns
    -------
    Z : (nf,) complex array
    K : (nf, nu) complex array
    """
    w = omega
    T = hold_period(hold_fs, w)
    Z = zoh_factor(w, hold_fs)
    A = model.actuator_factors(w)
    K = 1.0 - Z[:, None] * A
    g, a1, a0 = actuator_coefficients(model)
    for k, j in enumerate(model.actuator_inputs):
        K[:, j] = zoh_actuator_terms(w, g[k], a1[k], a0[k], T)[0] - Z * A[:, j]
    return Z, K


def sampled_inertance_basis(omega: ArrayLike, f: ArrayLike, zeta: ArrayLike,
                            hold_fs: float | None = None) -> np.ndarray:
    """Inertance modal fractions of eq. 5.1 as a sampled-data experiment measures them.

    Column ``m`` is the FRF of the unit-residue mode
    ``s^2 / (s^2 + 2 zeta_m f_m s + f_m^2)``.  With ``hold_fs`` it is the
    *exact* zero-order-hold discretisation of that mode evaluated at
    ``z = exp(j w / hold_fs)`` (what :func:`cfs_support.experiment.exact_frf`
    gives for a held input), so a modal model ``sum_m R^(m) Q_m + D``
    built on it reproduces sampled data also where
    :func:`sampled_frd` (first order in the hold)
    does not: modes near or above the Nyquist frequency, whose aliased
    response is felt in band, and channels whose low-frequency value is a
    small difference of large residues (a rotational port below a stiff
    local mode).  Without ``hold_fs`` it is the continuous
    :func:`cfs_support.modal.modal_factor`.

    Parameters
    ----------
    omega : (nf,) array
        Frequencies in rad/s (below the Nyquist frequency with ``hold_fs``).
    f, zeta : (M,) arrays
        Natural frequencies (rad/s, > 0) and damping ratios (0 <= zeta < 1
        with ``hold_fs``).
    hold_fs : float, optional
        Sampling rate of the hold (Hz).

    Returns
    -------
    Q : (nf, M) complex array
    """
    w = as_frequency_grid(omega)
    f = np.atleast_1d(np.asarray(f, float))
    z = np.atleast_1d(np.asarray(zeta, float))
    if f.ndim != 1 or f.shape != z.shape or not (np.all(np.isfinite(f)) and np.all(np.isfinite(z))):
        raise ValueError(f"f and zeta must be finite 1-D arrays of one length, got shapes {f.shape} and {z.shape}")
    if np.any(f <= 0) or np.any(z < 0):
        raise ValueError("natural frequencies f must be positive and damping ratios zeta non-negative")
    T = hold_period(hold_fs, w)
    if T is None:
        return modal_factor(w, f, z, "inertance")
    if np.any(z >= 1):
        raise ValueError("damping ratios must be below 1 (oscillatory modes) for the sampled basis")
    return np.stack([zoh_inertance_fraction(w, 2 * zm * fm, fm ** 2, T) for fm, zm in zip(f, z)], axis=1)


# ====================================================== residue basis
def modal_basis(w: np.ndarray, f: np.ndarray, z: np.ndarray, form: str, A_j: np.ndarray, residual: bool,
                zoh: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Columns of one input's FRF that are linear in its residues at fixed poles (eq. 3.1).

    Column ``m`` is ``Q_m A_j`` (modal fraction times actuator factor),
    plus a constant column for the residual; with ``zoh = (Z, K_j)`` the
    columns are those of :func:`sampled_frd`, ``Z Q_m A_j + K_j Q_m^inf``.

    Parameters
    ----------
    w : (nf,) array
    f, z : (M,) arrays
        Natural frequencies (rad/s) and damping ratios.
    form : {'inertance', 'mobility', 'receptance'}
    A_j : (nf,) complex array
        Actuator factor of the input (ones without actuator).
    residual : bool
        Append the residual column.
    zoh : (Z, K_j), optional
        Hold terms (:func:`hold_terms`).

    Returns
    -------
    (nf, M [+1]) complex array
    """
    Q = modal_factor(w, f, z, form)
    if residual:
        Q = np.hstack([Q, np.ones((w.size, 1))])
    if zoh is None:
        return Q * A_j[:, None]
    Z, K_j = zoh  # sampled_frd: Z S A + K S_inf
    Qi = np.full(Q.shape[1], high_frequency_fraction(form))
    if residual:
        Qi[-1] = 1.0
    return Z[:, None] * Q * A_j[:, None] + K_j[:, None] * Qi[None, :]


# ============================================================ parameter layout
class ModalParameterLayout:
    """Parameter vector of eq. 3.4 (plus actuator terms) and the model's analytic derivatives.

    The fitters of :mod:`cfs_support.identification` iterate on this vector;
    :meth:`evaluate` is the forward model (continuous, or the sampled-data
    model of :func:`sampled_frd` with ``hold_T``) and its Jacobian.

    Order: ``b`` (M x nu, row-major: b_1^(1)..b_J^(1), b_1^(2), ...), ``c``
    (mode-major: c_1^(1)..c_I^(1), ...), ``f`` (M), ``zeta`` (M), then the
    residual -- ``b^r`` (nu) and ``c^r`` (ny) for ``'rank1'`` (eq. 3.1), the
    ``ny x nu`` matrix for ``'full'``, nothing for ``'none'`` -- then per
    actuator input its gain ``m_j``, ``a1 = p1+p2`` and ``a0 = p1 p2``.

    Parameters
    ----------
    M, ny, nu : int
        Modes, outputs, inputs.
    form : {'inertance', 'mobility', 'receptance'}
    residual : {'rank1', 'full', 'none'}
        Residual parametrisation (``'none'`` forced for non-inertance forms).
    actuator_inputs : sequence of int
    hold_T : float, optional
        Zero-order-hold period (s): evaluate the sampled-data model.

    Attributes
    ----------
    sl : dict
        Block name -> slice of the parameter vector.
    N : int
        Length of the parameter vector.
    """

    def __init__(self, M: int, ny: int, nu: int, form: str, residual: str, actuator_inputs: Sequence[int],
                 hold_T: float | None = None) -> None:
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

    def pack(self, model: ModalModel) -> np.ndarray:
        """Parameter vector of ``model`` (a rank-one residual by its dominant singular pair)."""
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
        g, a1, a0 = actuator_coefficients(model)
        x[self.sl["gain"]], x[self.sl["a1"]], x[self.sl["a0"]] = g, a1, a0
        return x

    def parts(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``b, c, f, zeta, R`` of the parameter vector ``x``."""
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

    def model(self, x: np.ndarray, info: dict | None = None) -> ModalModel:
        """The :class:`ModalModel` of the parameter vector ``x``."""
        b, c, f, z, R = self.parts(x)
        kw = {}
        if self.act:
            kw = dict(
                actuator_inputs=self.act,
                actuator_gain=x[self.sl["gain"]].copy(),
                actuator_poles=np.array(
                    [poles_from_coefficients(a1, a0) for a1, a0 in zip(x[self.sl["a1"]], x[self.sl["a0"]])]
                ),
            )
        return ModalModel(f=f.copy(), zeta=np.abs(z), c=c.copy(), b=b.copy(), residual=R.copy(),
                          form=self.form, info=dict(info or {}), **kw)

    def names(self) -> list[str]:
        """Name of each entry of the parameter vector (e.g. ``'b[0,1]'``)."""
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

    def evaluate(self, x: np.ndarray, w: np.ndarray, jac: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
        """Model FRF ``T`` (nf, ny, nu) and, if asked, ``dT/dx`` (nf, ny, nu, N).

        For many evaluations on one grid, :meth:`on_grid` gives the same
        result with the grid's terms computed once.
        """
        return self.on_grid(w)(x, jac)

    def on_grid(self, w: np.ndarray) -> Callable[..., tuple[np.ndarray, np.ndarray | None]]:
        """:meth:`evaluate` on a fixed frequency grid: ``T_of(x, jac=False) -> (T, dT/dx or None)``.

        The terms that depend on the grid alone (the modal fractions'
        ``w**2`` and numerator, :func:`cfs_support.modal.modal_factor_on_grid`;
        the hold factor ``Z`` of :func:`zoh_factor`) are computed once; each
        call gives exactly what :meth:`evaluate` gives (the same arithmetic).
        The fitters of 3.2 evaluate the model thousands of times on one grid.

        Parameters
        ----------
        w : (nf,) array
            Frequencies, rad/s (not copied: do not change it while the
            function is in use).

        Returns
        -------
        callable
        """
        q = modal_factor_on_grid(w, self.form)
        Z = None
        if self.hold_T is not None:
            xw = w * self.hold_T
            Z = -np.expm1(-1j * xw) / (1j * xw)

        zoh_cache = {}  # (a1, a0) -> sampled actuator fraction: the poles are held in the thesis fits

        def T_of(x: np.ndarray, jac: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
            return self._evaluate(x, w, q, Z, jac, zoh_cache)

        return T_of

    def _evaluate(self, x, w, q, Z, jac, zoh_cache=None):
        M, ny, nu = self.M, self.ny, self.nu
        b, c, f, z, R = self.parts(x)
        nf = w.size
        Q = q(f, z)
        # A_j = 1 without actuator dynamics; not needed at all by the continuous model without them and a Jacobian
        A = np.ones((nf, nu), complex) if (self.act or jac or self.hold_T is not None) else None
        act_terms = []
        for k, j in enumerate(self.act):
            Aj, A1, dA1, dA0 = actuator_terms(w, x[self.sl["gain"]][k], x[self.sl["a1"]][k], x[self.sl["a0"]][k])
            A[:, j] = Aj
            act_terms.append((j, A1, dA1, dA0))
        # einsum's greedy contraction order as one matmul (modal_sum): the same arithmetic, without einsum's
        # per-call parsing (most of a thesis fit on the small problems of Tables 3.1-3.2)
        Tb = modal_sum(Q, c, b) + R[None]  # (also without a residual: a C-ordered T, as the error sums expect)
        # A_j = 1 without actuator dynamics: the product would copy Tb unchanged
        T = Tb * A[:, None, :] if self.act else Tb
        if self.hold_T is not None:
            K, zoh_terms = self._hold_terms(x, w, A, Z, jac, {} if zoh_cache is None else zoh_cache)
            Sinf = high_frequency_fraction(self.form) * (c @ b) + R
            T = Z[:, None, None] * T + K[:, None, :] * Sinf[None]
        if not jac:
            return T, None
        W = w[:, None]
        den = (f[None, :] ** 2 - W**2) + 2j * f[None, :] * z[None, :] * W
        d = np.zeros((nf, ny, nu, self.N), complex)
        # b_mj: A_j Q_m c_im on column j
        db = d[..., self.sl["b"]].reshape(nf, ny, nu, M, nu)  # views of d: written in place
        for j in range(nu):
            db[:, :, j, :, j] = A[:, j, None, None] * Q[:, None, :] * c[None, :, :]
        dc = d[..., self.sl["c"]].reshape(nf, ny, nu, M, ny)
        for i in range(ny):
            dc[:, i, :, :, i] = A[:, :, None] * Q[:, None, :] * b.T[None, :, :]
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

    def _hold_terms(self, x, w, A, Z, jac, cache):
        """``K_j = A_j^ZOH - Z A_j`` and, with ``jac``, per actuator the ZOH factor's derivatives.

        ``cache`` maps ``(a1, a0)`` to the unit-gain sampled factor (:func:`zoh_inertance_fraction`, a
        matrix exponential per actuator) already computed on this grid.
        """
        T = self.hold_T
        K = 1.0 - Z[:, None] * A
        terms = []
        for k, j in enumerate(self.act):
            g, a1, a0 = x[self.sl["gain"]][k], x[self.sl["a1"]][k], x[self.sl["a0"]][k]
            if jac:
                Ad, Ad1, dAd1, dAd0 = zoh_actuator_terms(w, g, a1, a0, T)
                terms.append((Ad1, dAd1, dAd0))
            else:  # the factor alone (zoh_actuator_terms' first term), without its finite-difference derivatives
                key = (float(a1), float(a0))
                if key not in cache:
                    if len(cache) >= 64:
                        cache.clear()
                    cache[key] = zoh_inertance_fraction(w, a1, a0, T)
                Ad = g * cache[key]
            K[:, j] = Ad - Z * A[:, j]
        return K, terms

    def _sinf_jacobian(self, x):
        """Derivatives ``(ny, nu, N)`` of the high-frequency limit ``S^inf = q_inf c b + R``."""
        M, ny, nu = self.M, self.ny, self.nu
        b, c, _, _, _ = self.parts(x)
        qi = high_frequency_fraction(self.form)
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


def free_parameter_mask(lay: ModalParameterLayout, free: dict | ArrayLike | None,
                        default_fixed: Sequence[str] = ()) -> np.ndarray:
    """Boolean mask of the free entries of a parameter vector.

    Parameters
    ----------
    lay : ModalParameterLayout
    free : dict, bool array or None
        ``None``: all free except the blocks ``default_fixed``; a dict maps
        block names (``'b'``, ``'c'``, ``'f'``, ``'zeta'``, ``'br'``,
        ``'cr'``, ``'R'``, ``'gain'``, ...) to boolean arrays of the block's
        shape (unnamed blocks stay as the default); a boolean vector of length
        ``lay.N`` is used as is.
    default_fixed : sequence of str
        Blocks fixed by default.

    Returns
    -------
    (N,) bool array

    Raises
    ------
    ValueError
        Unknown block name or wrong size.
    """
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
