"""The simulated modal-test experiment of thesis sections 3.5.1-3.5.2.

An experiment is run on *any* continuous-time :class:`control.StateSpace`
(this module never imports the truth simulator): one input at a time is
driven with a digital excitation, the system is simulated **in the time
domain** (exact zero-order-hold discretisation at the sampling rate, as the
D/A converter of 3.4.4 holds each sample), white sensor noise is added to the
sampled outputs, the FFT of each output is divided by the FFT of the input,
three repetitions are averaged in the frequency domain, and the single-input
(SIMO) sets are assembled into one MIMO data set (3.5.1-3.5.2, 3.2).

Excitations
-----------
* ``"chirp"``: the sine-squared-windowed exponential sweep of eq. 3.13,
  ``sin^2(pi t/T) sin(int_0^t w_i exp((tau/T) ln(w_f/w_i)) dtau)``, from
  0.2 to 20 Hz in T = 40.96 s at 200 Hz (8192 samples).  It starts and ends
  at zero, so no window is needed (3.5.1); its spectrum is smooth in
  magnitude and phase (Figure 3.8).
* ``"pseudo_random"``: a periodic-random (random-phase, flat-amplitude
  multisine) signal over the same band, one period applied from rest, with
  the chirp's RMS.  Its FFT has random phase from bin to bin, so the
  transient-leakage error of the FFT division is rough in phase - the
  comparison of 3.5.1 (:func:`excitation_comparison`).

Record length
-------------
With the thesis's 40.96 s record the lightly damped first modes
(1/(zeta w) ~ 15 s) have not decayed when the record ends, so ``Y/U`` is
biased near them (:func:`record_length_bias` quantifies it).  The remedy
implemented here is the chirp followed by silence: ``record`` longer than
``excitation_length`` zero-pads the input (the output keeps ringing and is
recorded until it has decayed); the FRF is then returned on the finer grid
``2 pi k / record``, which contains the 40.96 s grid as every
``record/40.96``-th point.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt

import control

from .validation import as_frequency_grid, as_frd_array, as_rng
from .systems import discretize, ss_matrices
from .stability import classify_stability

#: Inputs of a system: indices or labels (None: all).
Inputs = int | str | Sequence[int | str] | None

__all__ = [
    "chirp",
    "chirp_spectrum",
    "pseudo_random",
    "excitation_signal",
    "simulate_siso_experiments",
    "measure_frf",
    "assemble_mimo",
    "exact_frf",
    "record_length_bias",
    "phase_roughness",
    "excitation_comparison",
    "sinusoidal_steady_state",
    "stepped_sine_measurement",
    "steady_state_modal_amplitudes",
    "modal_excitation_purity",
    "band_select",
    "with_relative_noise",
]


def _check_timing(fs, duration, name="record"):
    if not np.isscalar(fs) or not np.isfinite(fs) or fs <= 0:
        raise ValueError(f"fs must be a positive sampling rate in Hz, got {fs!r}")
    if not np.isscalar(duration) or not np.isfinite(duration) or duration <= 0:
        raise ValueError(f"{name} must be a positive duration in s, got {duration!r}")
    n = int(round(duration * fs))
    if abs(n - duration * fs) > 1e-6 * max(1.0, duration * fs):
        raise ValueError(f"{name}={duration} s is not a whole number of samples at fs={fs} Hz")
    if n < 4:
        raise ValueError(f"{name}={duration} s gives only {n} samples at fs={fs} Hz")
    return n


def _check_band(band, fs):
    try:
        f0, f1 = (float(b) for b in band)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"band must be a pair (f_start, f_end) in Hz, got {band!r}") from exc
    if not (0 < f0 < f1):
        raise ValueError(f"band must satisfy 0 < f_start < f_end, got {band!r}")
    if f1 >= fs / 2:
        raise ValueError(f"band end {f1} Hz is not below the Nyquist frequency {fs / 2} Hz")
    return f0, f1


def chirp(fs: float = 200.0, duration: float = 40.96,
          band: tuple[float, float] = (0.2, 20.0)) -> tuple[np.ndarray, np.ndarray]:
    """Sine-squared-windowed exponential chirp of eq. 3.13.

    Parameters
    ----------
    fs : float
        Sampling rate in Hz (200 Hz in 3.5.1).
    duration : float
        Sweep time ``T`` in s (40.96 s).
    band : (float, float)
        Initial and final sweep frequencies in Hz (0.2 and 20 Hz).

    Returns
    -------
    t, u : ndarray
        Sample times ``k/fs`` (k = 0..N-1) and the unit-amplitude excitation.
        ``u[0] == 0`` and ``u(T) = 0``; the phase integral of eq. 3.13 is
        evaluated in closed form,
        ``w_i T / ln(w_f/w_i) * (exp((t/T) ln(w_f/w_i)) - 1)``.
    """
    n = _check_timing(fs, duration, "duration")
    f0, f1 = _check_band(band, fs)
    T = n / fs
    w_i, w_f = 2 * np.pi * f0, 2 * np.pi * f1
    lr = math.log(w_f / w_i)
    t = np.arange(n) / fs
    phase = w_i * T / lr * np.expm1(t / T * lr)
    u = np.sin(np.pi * t / T) ** 2 * np.sin(phase)
    return t, u


def chirp_spectrum(fs: float = 200.0, duration: float = 40.96, band: tuple[float, float] = (0.2, 20.0),
                   record: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """FFT of the chirp (Figure 3.8), on the positive-frequency grid.

    Returns
    -------
    omega, U : ndarray
        ``omega = 2 pi k / record`` (rad/s, k = 1..N/2) and the DFT of the
        (zero-padded to ``record``) chirp, scaled by ``1/fs`` so that it
        approximates the continuous Fourier transform.
    """
    t, u = chirp(fs, duration, band)
    n_rec = len(u) if record is None else _check_timing(fs, record)
    if n_rec < len(u):
        raise ValueError(f"record={record} s is shorter than the chirp duration {duration} s")
    U = np.fft.rfft(u, n=n_rec) / fs
    omega = 2 * np.pi * np.fft.rfftfreq(n_rec, 1 / fs)
    return omega[1:], U[1:]


def pseudo_random(fs: float = 200.0, duration: float = 40.96, band: tuple[float, float] = (0.2, 20.0),
                  rng: np.random.Generator | int | None = None,
                  rms: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """One period of a pseudo-random (random-phase multisine) excitation.

    Flat amplitude on every DFT bin inside ``band``, uniformly random phase,
    zero elsewhere; scaled to ``rms`` (default: the RMS of the chirp with
    the same ``fs``, ``duration``, ``band``).

    Parameters
    ----------
    rng : numpy.random.Generator or int, optional
        Source of the random phases (default seed 0).
    """
    n = _check_timing(fs, duration, "duration")
    f0, f1 = _check_band(band, fs)
    rng = as_rng(rng)
    f = np.fft.rfftfreq(n, 1 / fs)
    sel = (f >= f0) & (f <= f1)
    spec = np.zeros(f.size, complex)
    spec[sel] = np.exp(2j * np.pi * rng.random(int(sel.sum())))
    u = np.fft.irfft(spec, n=n)
    if rms is None:
        rms = np.sqrt(np.mean(chirp(fs, duration, band)[1] ** 2))
    u *= rms / np.sqrt(np.mean(u ** 2))
    return np.arange(n) / fs, u


def excitation_signal(kind: str = "chirp", fs: float = 200.0, duration: float = 40.96,
                      band: tuple[float, float] = (0.2, 20.0),
                      rng: np.random.Generator | int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Excitation by name: ``"chirp"`` (eq. 3.13) or ``"pseudo_random"``."""
    if kind == "chirp":
        return chirp(fs, duration, band)
    if kind == "pseudo_random":
        return pseudo_random(fs, duration, band, rng=rng)
    raise ValueError(f"excitation must be 'chirp' or 'pseudo_random', got {kind!r}")


def _check_sys(sys):
    if not isinstance(sys, control.StateSpace):
        raise TypeError(f"sys must be a control.StateSpace, got {type(sys).__name__}")
    if not sys.isctime():
        raise ValueError("sys must be a continuous-time StateSpace (dt=0)")
    if sys.nstates == 0:
        return
    rep = classify_stability(sys)
    if not rep.is_stable:
        raise ValueError(f"sys is {rep.kind.value}, not asymptotically stable (max Re s = {rep.margin:.3g}, "
                         "cfs_support.stability): an FRF experiment needs decaying responses")


def _input_indices(sys, inputs):
    if inputs is None:
        return list(range(sys.ninputs))
    if isinstance(inputs, (str, int, np.integer)):
        inputs = [inputs]
    labels = list(sys.input_labels)
    idx = []
    for item in inputs:
        if isinstance(item, str):
            if item not in labels:
                raise ValueError(f"input {item!r} is not an input of sys (inputs: {labels})")
            idx.append(labels.index(item))
        elif isinstance(item, (int, np.integer)) and 0 <= item < sys.ninputs:
            idx.append(int(item))
        else:
            raise ValueError(f"input index {item!r} out of range for {sys.ninputs} inputs")
    if len(set(idx)) != len(idx):
        raise ValueError(f"inputs lists a channel twice: {inputs!r}")
    return idx


def simulate_siso_experiments(sys: control.StateSpace, u: npt.ArrayLike, fs: float = 200.0,
                              inputs: Inputs = None, hold: str = "zoh") -> np.ndarray:
    """Time-domain response to ``u`` applied to each selected input in turn.

    All single-input experiments are run at once: the state matrix ``X``
    holds one column per experiment and is propagated with the exact
    discrete matrices, ``X[k+1] = Ad X[k] + Bd[:, inputs] u[k]``,
    ``Y[k] = Cd X[k] + Dd[:, inputs] u[k]`` (a plain recursion, written out
    rather than :func:`scipy.signal.dlsim` so that the experiments share one
    loop; the cost is one small matrix product per sample).

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time, stable system, initially at rest.
    u : array_like
        Excitation samples (1-D).

    Returns
    -------
    y : ndarray, shape (N, ny, n_inputs)
        Noise-free sampled outputs.
    """
    _check_sys(sys)
    u = np.asarray(u, float)
    if u.ndim != 1 or u.size < 2:
        raise ValueError(f"u must be a 1-D excitation record, got shape {u.shape}")
    if not np.all(np.isfinite(u)):
        raise ValueError("u contains NaN or inf")
    idx = _input_indices(sys, inputs)
    Ad, Bd, Cd, Dd = ss_matrices(discretize(sys, fs, hold))
    Bs = Bd[:, idx]
    Ds = Dd[:, idx]
    n, m, N = Ad.shape[0], len(idx), u.size
    X = np.zeros((N, n, m))
    x = np.zeros((n, m))
    for k in range(N):
        X[k] = x
        x = Ad @ x + Bs * u[k]
    y = np.einsum("ij,kjm->kim", Cd, X) + Ds[None, :, :] * u[:, None, None]
    return y


def measure_frf(sys: control.StateSpace, inputs: Inputs = None, rng: np.random.Generator | int | None = None,
                noise: float = 0.01, n_avg: int = 3, record: float = 40.96, fs: float = 200.0,
                excitation: str = "chirp", excitation_length: float = 40.96, band: tuple[float, float] = (0.2, 20.0),
                hold: str = "zoh", grid: str = "record",
                return_details: bool = False) -> tuple[np.ndarray, np.ndarray] | tuple[np.ndarray, np.ndarray, dict]:
    """Simulated FRF measurement (3.5.1): excite, simulate, add noise, divide FFTs.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time, stable system (e.g. the CFS truth), at rest.
    inputs : sequence of str or int, optional
        Inputs excited one at a time (default: all); the SIMO sets are
        assembled into one MIMO set with the inputs in this order.
    rng : numpy.random.Generator or int, optional
        Noise (and pseudo-random phase) source; default seed 0.
    noise : float
        Sensor noise standard deviation as a fraction of each output
        channel's RMS response during the excitation in that experiment
        (default 1 %); white, Gaussian, independent between channels,
        samples and repetitions, present over the whole record.
    n_avg : int
        Repetitions averaged in the frequency domain (3 in 3.5.1).
    record : float
        Record length in s.  ``record == excitation_length`` is the thesis's
        experiment; a longer record zero-pads the input (chirp followed by
        silence), the remedy for the unfinished decay of the first modes.
    fs : float
        Sampling rate in Hz.
    excitation : {"chirp", "pseudo_random"}
    excitation_length : float
        Duration of the excitation in s (the chirp's ``T``).
    band : (float, float)
        Excitation band in Hz; the FRF is returned on the DFT bins inside it.
    hold : {"zoh", "foh"}
        D/A hold used for the exact discretisation.
    grid : {"record", "excitation"}
        ``"record"``: all DFT bins of the record (``2 pi k / record``);
        ``"excitation"``: only the bins of the excitation-length grid
        (``2 pi k / excitation_length``; ``record`` must be a whole multiple
        of ``excitation_length``) - the thesis's grid, free of the
        truncation bias when ``record`` is long.
    return_details : bool
        Also return a dict with the excitation, the clean and noisy records
        and the noise levels.

    Returns
    -------
    omega : ndarray, shape (nf,)
        Frequencies in rad/s (DFT bins ``2 pi k / record`` inside ``band``).
    H : ndarray, shape (nf, ny, n_inputs)
        Averaged FRF estimate ``mean_r FFT(y_r) / FFT(u)``.
    details : dict, only if ``return_details``
    """
    _check_sys(sys)
    if not np.isscalar(noise) or not np.isfinite(noise) or noise < 0:
        raise ValueError(f"noise must be a non-negative fraction, got {noise!r}")
    if not isinstance(n_avg, (int, np.integer)) or n_avg < 1:
        raise ValueError(f"n_avg must be a positive integer, got {n_avg!r}")
    n_exc = _check_timing(fs, excitation_length, "excitation_length")
    n_rec = _check_timing(fs, record, "record")
    if n_rec < n_exc:
        raise ValueError(
            f"record={record} s is shorter than excitation_length={excitation_length} s")
    f0, f1 = _check_band(band, fs)
    if grid not in ("record", "excitation"):
        raise ValueError(f"grid must be 'record' or 'excitation', got {grid!r}")
    step = 1
    if grid == "excitation":
        step = n_rec // n_exc
        if step * n_exc != n_rec:
            raise ValueError(
                f"grid='excitation' needs record ({record} s) to be a whole multiple of "
                f"excitation_length ({excitation_length} s)")
    rng = as_rng(rng)
    idx = _input_indices(sys, inputs)
    _, u_exc = excitation_signal(excitation, fs, excitation_length, band, rng=rng)
    u = np.zeros(n_rec)
    u[:n_exc] = u_exc
    y = simulate_siso_experiments(sys, u, fs, idx, hold)          # (N, ny, m)
    rms = np.sqrt(np.mean(y[:n_exc] ** 2, axis=0))                  # (ny, m)
    sigma = noise * rms
    f = np.fft.rfftfreq(n_rec, 1 / fs)
    sel = (f >= f0 - 1e-12) & (f <= f1 + 1e-12)
    if step > 1:
        sel &= (np.arange(f.size) % step) == 0
    U = np.fft.rfft(u)[sel]
    Y_clean = np.fft.rfft(y, axis=0)[sel]
    H = np.zeros(Y_clean.shape, complex)
    noisy = []
    for _ in range(n_avg):
        e = rng.standard_normal(y.shape) * sigma[None, :, :]
        Yr = Y_clean + np.fft.rfft(e, axis=0)[sel]
        H += Yr / U[:, None, None]
        if return_details:
            noisy.append(y + e)
    H /= n_avg
    omega = 2 * np.pi * f[sel]
    if return_details:
        return omega, H, {"t": np.arange(n_rec) / fs, "u": u, "y_clean": y,
                          "y_noisy": noisy, "noise_std": sigma,
                          "input_names": [sys.input_labels[i] for i in idx],
                          "output_names": list(sys.output_labels)}
    return omega, H


def assemble_mimo(frf_sets: Sequence[tuple[npt.ArrayLike, npt.ArrayLike]]) -> tuple[np.ndarray, np.ndarray]:
    """Assemble SIMO FRF sets into one MIMO set (3.2, 3.5.2).

    Parameters
    ----------
    frf_sets : sequence of (omega, H)
        Each ``H`` of shape ``(nf, ny, nu_k)`` (a 1-input set may also be
        ``(nf, ny)``), all on the same frequency grid and with the same
        outputs.

    Returns
    -------
    omega, H : ndarray
        ``H`` of shape ``(nf, ny, sum nu_k)``, inputs in the order given.
    """
    if len(frf_sets) == 0:
        raise ValueError("frf_sets is empty: at least one SIMO set is needed")
    omega0 = None
    blocks = []
    for k, item in enumerate(frf_sets):
        try:
            w, H = item
        except (TypeError, ValueError) as exc:
            raise ValueError(f"frf_sets[{k}] must be a pair (omega, H)") from exc
        w = as_frequency_grid(w, name=f"omega of set {k}")
        H = np.asarray(H)
        if H.ndim == 2:
            H = H[:, :, None]
        H = as_frd_array(H, nf=w.size, name=f"H of set {k}")
        if omega0 is None:
            omega0, ny = w, H.shape[1]
        else:
            if w.shape != omega0.shape or not np.allclose(w, omega0, rtol=1e-12, atol=0):
                raise ValueError(f"set {k} has a frequency grid different from set 0")
            if H.shape[1] != ny:
                raise ValueError(f"set {k} has {H.shape[1]} outputs, set 0 has {ny}")
        blocks.append(H)
    return omega0, np.concatenate(blocks, axis=2)


def exact_frf(sys: control.StateSpace, omega: npt.ArrayLike, fs: float | None = None, hold: str = "zoh",
              inputs: Inputs = None) -> np.ndarray:
    """Exact frequency response of ``sys`` (the reference for the estimates).

    ``fs=None``: the continuous ``C (j w I - A)^-1 B + D``.  With ``fs`` the
    response of the exact sampled-data model (``discretize``) at
    ``z = exp(j w / fs)`` - what a noise-free, transient-free experiment
    through a D/A hold measures.

    Returns
    -------
    H : ndarray, shape (nf, ny, n_inputs)
    """
    if not isinstance(sys, control.StateSpace):
        raise TypeError(f"sys must be a control.StateSpace, got {type(sys).__name__}")
    w = as_frequency_grid(omega)
    idx = _input_indices(sys, inputs)
    if fs is None:
        A, B, C, D = sys.A, sys.B, sys.C, sys.D
        s = 1j * w
    else:
        A, B, C, D = ss_matrices(discretize(sys, fs, hold))
        s = np.exp(1j * w / fs)
    B, D = B[:, idx], D[:, idx]
    n = A.shape[0]
    # diagonalise when well conditioned (fast), otherwise solve per frequency
    lam, V = np.linalg.eig(A)
    if np.linalg.cond(V) < 1e8:
        CV = C @ V
        VB = np.linalg.solve(V, B)
        H = np.einsum("ij,fj,jk->fik", CV, 1.0 / (s[:, None] - lam[None, :]), VB) + D[None]
    else:
        I = np.eye(n)
        H = np.stack([C @ np.linalg.solve(si * I - A, B) + D for si in s])
    return H


def record_length_bias(sys: control.StateSpace, inputs: Inputs = None, fs: float = 200.0,
                       excitation_length: float = 40.96, remedy_record: float | None = None,
                       band: tuple[float, float] = (0.2, 20.0), window: tuple[float, float] = (4.0, 7.5)) -> dict:
    """Bias of the noise-free FRF from the unfinished decay of the first modes.

    Runs the noise-free experiment with the thesis's record
    (``record == excitation_length``) and with the remedy (chirp followed by
    silence, ``remedy_record``, default 4 x the excitation), and compares
    both with the exact sampled-data FRF on the common (coarse) grid.

    Parameters
    ----------
    window : (float, float)
        Frequency window in rad/s where the bias is reported (default around
        the first bending pair).

    Returns
    -------
    dict
        ``standard`` and ``remedy``: ``max_rel_error_window`` (max over the
        window and all channels of ``|H_est - H_exact| / max|H_exact|`` of
        that channel), ``max_rel_error_band`` (same over the whole band),
        ``peak_magnitude_error`` (relative error of the largest peak
        magnitude in the window, worst channel); ``record`` lengths.
    """
    if remedy_record is None:
        remedy_record = 4 * excitation_length
    out = {}
    for key, rec in (("standard", excitation_length), ("remedy", remedy_record)):
        w, H = measure_frf(sys, inputs=inputs, noise=0.0, n_avg=1, record=rec, fs=fs,
                           excitation="chirp", excitation_length=excitation_length, band=band,
                           grid="excitation")
        Hx = exact_frf(sys, w, fs=fs, inputs=inputs)
        scale = np.max(np.abs(Hx), axis=0)
        scale[scale == 0] = 1.0
        err = np.abs(H - Hx) / scale[None]
        win = (w >= window[0]) & (w <= window[1])
        pk_est = np.max(np.abs(H[win]), axis=0)
        pk_ex = np.max(np.abs(Hx[win]), axis=0)
        mask = pk_ex > 1e-3 * np.max(pk_ex)
        out[key] = {"record": float(rec),
                    "max_rel_error_window": float(np.max(err[win])),
                    "max_rel_error_band": float(np.max(err)),
                    "peak_magnitude_error": float(np.max(np.abs(pk_est[mask] / pk_ex[mask] - 1)))}
    return out


def phase_roughness(omega: npt.ArrayLike, H: npt.ArrayLike) -> float:
    """Roughness of the FRF phase: RMS of the second difference of the phase.

    The phase differences are taken as ``angle(H[k+1]/H[k])`` (no
    unwrapping needed), so the value is the RMS (radians, over frequencies
    and channels) of the change of the phase slope from bin to bin.
    """
    w = as_frequency_grid(omega)
    H = as_frd_array(H, nf=w.size)
    if w.size < 3:
        raise ValueError("phase_roughness needs at least 3 frequencies")
    with np.errstate(divide="ignore", invalid="ignore"):
        d1 = np.angle(H[1:] / H[:-1])
    d2 = np.diff(d1, axis=0)
    d2 = (d2 + np.pi) % (2 * np.pi) - np.pi
    return float(np.sqrt(np.nanmean(d2 ** 2)))


def excitation_comparison(sys: control.StateSpace, inputs: Inputs = None,
                          rng: np.random.Generator | int | None = None, noise: float = 0.01, n_avg: int = 3,
                          fs: float = 200.0, record: float = 40.96, band: tuple[float, float] = (0.2, 20.0),
                          window: tuple[float, float] = (4.0, 45.0)) -> dict:
    """Chirp vs pseudo-random excitation (3.5.1): errors and phase roughness.

    Both excitations have the same RMS and the same record (the thesis's
    40.96 s, applied from rest); each estimate is compared, inside
    ``window`` (rad/s, default the band of the nine modes), with the exact
    sampled-data FRF.

    Returns
    -------
    dict
        For ``"chirp"`` and ``"pseudo_random"``: ``phase_roughness`` (rad,
        see :func:`phase_roughness`), ``rms_phase_error_deg`` (RMS over
        frequencies and channels of the phase error, degrees) and
        ``rms_error`` (RMS of ``|H - H_exact|`` relative to each channel's
        peak); plus ``"exact_phase_roughness"``.
    """
    rng = as_rng(rng)
    out = {}
    Hx = None
    for kind in ("chirp", "pseudo_random"):
        w, H = measure_frf(sys, inputs=inputs, rng=rng, noise=noise, n_avg=n_avg, record=record,
                           fs=fs, excitation=kind, excitation_length=record, band=band)
        win = (w >= window[0]) & (w <= window[1])
        if win.sum() < 3:
            raise ValueError(f"window {window} rad/s holds fewer than 3 frequencies of the grid")
        w, H = w[win], H[win]
        if Hx is None:
            Hx = exact_frf(sys, w, fs=fs, inputs=inputs)
            out["exact_phase_roughness"] = phase_roughness(w, Hx)
            scale = np.max(np.abs(Hx), axis=0)
            scale[scale == 0] = 1.0
        dphi = np.angle(H / Hx)
        out[kind] = {"phase_roughness": phase_roughness(w, H),
                     "rms_phase_error_deg": float(np.degrees(np.sqrt(np.mean(dphi ** 2)))),
                     "rms_error": float(np.sqrt(np.mean((np.abs(H - Hx) / scale[None]) ** 2)))}
    return out


def sinusoidal_steady_state(sys: control.StateSpace, omega: float, u: npt.ArrayLike,
                            inputs: Inputs = None) -> tuple[np.ndarray, np.ndarray]:
    """Steady-state response to a multi-point sinusoidal excitation (3.5.4).

    All selected inputs are driven at the same frequency ``omega`` with the
    (real or complex) amplitudes ``u``: ``u_j(t) = Re(u_j exp(j omega t))``.
    After the transients have decayed (the system is stable) the state and
    output are ``Re(x exp(j omega t))``, ``Re(y exp(j omega t))`` with the
    phasors ``x = (j omega I - A)^-1 B u`` and ``y = C x + D u`` (solved
    directly, the exact limit of a long time-domain run).

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time, stable system.
    omega : float
        Excitation frequency, rad/s (positive).
    u : (n_inputs,) array_like
        Amplitude of each selected input (e.g. modal-excitation ratios from
        identified input weights).
    inputs : sequence of str or int, optional
        The driven inputs (default: all).

    Returns
    -------
    x : (nstates,) complex array
        State phasor.
    y : (ny,) complex array
        Output phasor.
    """
    _check_sys(sys)
    if not np.isscalar(omega) or not np.isfinite(omega) or omega <= 0:
        raise ValueError(f"omega must be a positive frequency in rad/s, got {omega!r}")
    idx = _input_indices(sys, inputs)
    u = np.atleast_1d(np.asarray(u))
    if u.shape != (len(idx),):
        raise ValueError(f"u must hold one amplitude per driven input ({len(idx)}), got shape {u.shape}")
    if not np.all(np.isfinite(u)):
        raise ValueError("u contains NaN or inf")
    B, D = sys.B[:, idx], sys.D[:, idx]
    x = np.linalg.solve(1j * omega * np.eye(sys.nstates) - sys.A, B @ u)
    return x, sys.C @ x + D @ u


def stepped_sine_measurement(sys: control.StateSpace, noise: float, rng: np.random.Generator | int | None = None,
                             fs: float | None = None, hold: str = "zoh",
                             inputs: Inputs = None) -> Callable[[npt.ArrayLike], np.ndarray]:
    """A stepped-sine experiment on ``sys``: exact FRF times ``1 + noise * eps`` (5.5).

    Returns the ``measure`` callable that
    :func:`cfs_support.identification.refine_resonance_grid` zooms with:
    every call measures the requested frequencies once, each value
    multiplied by ``1 + noise * eps`` with ``eps`` complex Gaussian of unit
    standard deviation (real and imaginary parts ``N(0, 1/2)``, drawn from
    ``rng`` in that order).  This is the relative measurement error of the
    Str1/Str2 experiments of notebook 05a, where the zoom bands around
    ``zeta ~ 1e-4`` resonances make FFT-based measurement (:func:`measure_frf`)
    unaffordable.

    Parameters
    ----------
    sys : control.StateSpace
        The simulated structure (continuous time).
    noise : float
        Relative noise level (standard deviation of ``|eps|``), >= 0.
    rng : numpy.random.Generator or int, optional
        Random generator or seed; the same generator is used on every call.
    fs, hold, inputs
        Passed to :func:`exact_frf` (``fs=None``: no hold).

    Returns
    -------
    measure : callable
        ``measure(w) -> H`` of shape ``(w.size, ny, nu)``.
    """
    _check_sys(sys)
    if not np.isscalar(noise) or not np.isfinite(noise) or noise < 0:
        raise ValueError(f"noise must be a finite relative level >= 0, got {noise!r}")
    rng = as_rng(rng)

    def measure(w: npt.ArrayLike) -> np.ndarray:
        H = exact_frf(sys, w, fs=fs, hold=hold, inputs=inputs)
        eps = (rng.standard_normal(H.shape) + 1j * rng.standard_normal(H.shape)) / np.sqrt(2)
        return H * (1 + noise * eps)

    return measure


def steady_state_modal_amplitudes(sys: control.StateSpace, omega: float, u: npt.ArrayLike, Phi: npt.ArrayLike,
                                  M: npt.ArrayLike, inputs: Inputs = None) -> np.ndarray:
    """Modal coordinates of the steady-state response to a sinusoidal drive (3.5.4).

    With the state phasor ``x`` of :func:`sinusoidal_steady_state` whose
    first ``n_dof`` entries are the displacements ``q`` and mass-normalised
    mode shapes ``Phi`` (``Phi^T M Phi = I``), the modal amplitudes are
    ``eta = Phi^T M q``.  ``Phi`` and ``M`` are passed in (the truth's, in
    the notebooks; this module never imports the truth simulators).

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time, stable system whose state starts with ``q``.
    omega : float
        Drive frequency, rad/s.
    u : (n_inputs,) array_like
        Amplitudes of the driven inputs.
    Phi : (n_dof, n_modes) array
        Mass-normalised mode shapes.
    M : (n_dof, n_dof) array
        Mass matrix.
    inputs : sequence of str or int, optional
        The driven inputs (default: all).

    Returns
    -------
    eta : (n_modes,) complex array
    """
    Phi = np.asarray(Phi)
    M = np.asarray(M)
    if Phi.ndim != 2 or M.ndim != 2 or M.shape != (Phi.shape[0], Phi.shape[0]):
        raise ValueError(f"Phi must be (n_dof, n_modes) and M (n_dof, n_dof), got shapes {Phi.shape} and {M.shape}")
    if not (np.all(np.isfinite(Phi)) and np.all(np.isfinite(M))):
        raise ValueError("Phi or M contains NaN or inf")
    n_dof = M.shape[0]
    _check_sys(sys)
    if sys.nstates < n_dof:
        raise ValueError(f"sys has {sys.nstates} states, fewer than the {n_dof} degrees of freedom of M")
    x, _ = sinusoidal_steady_state(sys, omega, u, inputs=inputs)
    return Phi.T @ M @ x[:n_dof]


def modal_excitation_purity(sys: control.StateSpace, omega: float, u: npt.ArrayLike, Phi: npt.ArrayLike,
                            M: npt.ArrayLike, target: int, other: int, inputs: Inputs = None) -> float:
    """Other mode's over target mode's steady-state modal amplitude (3.5.4).

    ``|eta_other| / |eta_target|`` from :func:`steady_state_modal_amplitudes`:
    0 for a drive that excites only the target mode (e.g. the pseudo-inverse
    of identified input weights of a closely spaced pair).

    Parameters
    ----------
    sys, omega, u, Phi, M, inputs
        As in :func:`steady_state_modal_amplitudes`.
    target, other : int
        Mode indices (columns of ``Phi``).

    Returns
    -------
    float
    """
    eta = steady_state_modal_amplitudes(sys, omega, u, Phi, M, inputs=inputs)
    for name, k in (("target", target), ("other", other)):
        if int(k) != k or not 0 <= k < eta.size:
            raise ValueError(f"{name} must be a mode index in 0..{eta.size - 1}, got {k!r}")
    if eta[target] == 0:
        raise ValueError("the drive does not excite the target mode (zero modal amplitude)")
    return float(abs(eta[other]) / abs(eta[target]))


def band_select(omega: npt.ArrayLike, H: npt.ArrayLike, band: tuple[float, float],
                stride: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """The measured frequencies inside ``band`` (closed), every ``stride``-th, and their FRF (3.5.2, 5.5).

    A measured set covers the whole excitation band (e.g. 0.2-20 Hz of the
    chirp); a fit uses the band of the modes it models, possibly thinned.

    Parameters
    ----------
    omega : (nf,) array
        Frequencies in rad/s, increasing.
    H : (nf, ...) array
        The FRF on ``omega`` (first axis frequency).
    band : (lo, hi)
        Closed interval in rad/s.
    stride : int
        Keep every ``stride``-th frequency of the band (>= 1).

    Returns
    -------
    omega_band, H_band : ndarray

    Raises
    ------
    ValueError
        A bad grid, data that do not match it, a bad band or stride, or no
        frequency in the band.
    """
    w = as_frequency_grid(omega)
    A = np.asarray(H)
    if A.ndim == 0 or A.shape[0] != w.size:
        raise ValueError(f"H has shape {A.shape}; expected {w.size} frequencies on its first axis")
    lo, hi = (float(b) for b in band)
    if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
        raise ValueError(f"band must be (lo, hi) with lo <= hi, got {band!r}")
    if int(stride) != stride or stride < 1:
        raise ValueError(f"stride must be a positive integer, got {stride!r}")
    sel = np.flatnonzero((w >= lo) & (w <= hi))[::int(stride)]
    if sel.size == 0:
        raise ValueError(f"no measured frequency in the band {band!r}")
    return w[sel], A[sel]


def with_relative_noise(H: npt.ArrayLike, noise: float, rng: np.random.Generator | int | None = None,
                        n_avg: int = 1) -> np.ndarray:
    """FRF values times ``1 + (noise / sqrt(n_avg)) eps``: relative sensor noise of an averaged reading (5.5).

    ``eps`` is complex Gaussian of unit standard deviation (real and
    imaginary parts ``N(0, 1/2)``, drawn from ``rng`` in that order, as in
    :func:`stepped_sine_measurement`); averaging ``n_avg`` readings per
    frequency divides the noise level by ``sqrt(n_avg)``.  E.g. the
    stepped-sine test of the ideal Case-3 fixture (5.7).

    Parameters
    ----------
    H : array_like
        Exact FRF values (any shape).
    noise : float
        Relative noise level of one reading, >= 0.
    rng : numpy.random.Generator or int, optional
        Random generator or seed.
    n_avg : int
        Readings averaged per value (>= 1).

    Returns
    -------
    ndarray
        Same shape as ``H``.

    Raises
    ------
    ValueError
        A negative or non-finite ``noise``, a bad ``n_avg``, or non-finite
        ``H``.
    """
    H = np.asarray(H)
    if not np.all(np.isfinite(H)):
        raise ValueError("H contains NaN or inf")
    if not np.isscalar(noise) or not np.isfinite(noise) or noise < 0:
        raise ValueError(f"noise must be a finite relative level >= 0, got {noise!r}")
    if int(n_avg) != n_avg or n_avg < 1:
        raise ValueError(f"n_avg must be a positive integer, got {n_avg!r}")
    rng = as_rng(rng)
    level = noise / np.sqrt(n_avg)
    return H * (1 + level * (rng.standard_normal(H.shape) + 1j * rng.standard_normal(H.shape)) / np.sqrt(2))


__all__ += ["modal_force_ratios"]


def modal_force_ratios(b: npt.ArrayLike, n_modes: int, inputs: Sequence[int]) -> np.ndarray:
    """Input force ratios that excite one mode of a group and not the others (3.5.4).

    With ``B`` the ``n_modes x len(inputs)`` matrix of identified input
    weights of the first ``n_modes`` modes on the chosen inputs, column ``m``
    of the Moore-Penrose pseudo-inverse ``B^+`` drives mode ``m`` with unit
    modal force and the other modes of the group with none (the modal
    excitation check of thesis 3.5.4, Fig. 3.12).

    Parameters
    ----------
    b : array_like, shape (M, n_inputs)
        Input weights of a modal model (``ModalModel.b``), modes ordered as wanted.
    n_modes : int
        Number of leading modes in the group (e.g. 2 for a closely spaced pair).
    inputs : sequence of int
        Input columns used for the drive (e.g. the voice coils).

    Returns
    -------
    numpy.ndarray, shape (len(inputs), n_modes)
        ``pinv(b[:n_modes][:, inputs])``; column ``m`` is the drive of mode ``m``.

    Raises
    ------
    ValueError
        ``b`` not a finite 2-D array, ``n_modes`` or ``inputs`` out of range.
    """
    b = np.asarray(b)
    if b.ndim != 2 or not np.all(np.isfinite(b)):
        raise ValueError(f"b must be a finite 2-D array of input weights, got shape {b.shape}")
    if int(n_modes) != n_modes or not 1 <= n_modes <= b.shape[0]:
        raise ValueError(f"n_modes must be an integer in 1..{b.shape[0]}, got {n_modes!r}")
    inputs = list(inputs)
    if not inputs or any(int(k) != k or not 0 <= k < b.shape[1] for k in inputs):
        raise ValueError(f"inputs must be non-empty column indices in 0..{b.shape[1] - 1}, got {inputs!r}")
    return np.linalg.pinv(b[:int(n_modes)][:, inputs])
