"""Chapter 7 evaluation of closed loops: peak reduction and least-damped poles.

Thesis Chapter 7 judges each controller by two numbers read off its plots:

* how much the modal peaks of the frequency response drop ("reduces the
  response at the first five modes by at least 10:1", Figs. 7.1-7.3,
  7.10-7.13): :func:`peak_reduction`, with the RMS sum over channels of the
  thesis's plots (Fig. 7.5);
* where the closed-loop poles nearest the stability boundary lie, and how
  much damping they have (7.2, "closed-loop poles nearest the imaginary
  axis"; the Str2 mode of the docked loops, Fig. 7.11):
  :func:`nearest_axis_poles`, :func:`least_damped_near`.

Poles may be continuous (s-plane) or of the 200 Hz discrete loops
(z-plane, mapped to ``s = log(z) fs``).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import control

from .validation import as_frd_array, as_frequency_grid

__all__ = [
    "PeakReduction",
    "peak_reduction",
    "AxisPoles",
    "nearest_axis_poles",
    "least_damped_near",
]


# ---------------------------------------------------------------------------
# frequency-domain evaluation (Figs. 7.1-7.3)
# ---------------------------------------------------------------------------
@dataclass
class PeakReduction:
    """Per-mode peak reduction (:func:`peak_reduction`).

    Attributes
    ----------
    mode_freqs : ndarray
        Mode frequencies [rad/s] searched around.
    open_peak, closed_peak : ndarray
        Largest open-/closed-loop magnitude in each window.
    open_peak_freq, closed_peak_freq : ndarray
        Frequencies [rad/s] of those maxima.
    ratio : ndarray
        ``open_peak / closed_peak`` (10 means "10:1").
    ratio_db : ndarray
        ``20 log10(ratio)``.
    max_amplification : float
        Largest ``closed/open`` magnitude ratio over the whole grid ("energy
        removed from these peaks is shifted to the regions between the open
        loop modes", 7.2); > 1 means the controller amplifies somewhere.
    max_amplification_freq : float
        Where it occurs [rad/s].
    """

    mode_freqs: np.ndarray
    open_peak: np.ndarray
    closed_peak: np.ndarray
    open_peak_freq: np.ndarray
    closed_peak_freq: np.ndarray
    ratio: np.ndarray
    ratio_db: np.ndarray
    max_amplification: float = np.nan
    max_amplification_freq: float = np.nan

    def meets(self, target: float = 10.0) -> bool:
        """True if every mode is reduced by at least ``target`` (e.g. 10:1)."""
        return bool(np.all(self.ratio >= target))


def _magnitude(H, nf, name, outputs, inputs, combine):
    A = as_frd_array(H, nf=nf, name=name)
    if outputs is not None:
        o = np.atleast_1d(np.asarray(outputs, dtype=int))
        if o.size == 0 or o.min() < 0 or o.max() >= A.shape[1]:
            raise ValueError(f"outputs {o.tolist()} out of range for {name} with {A.shape[1]} outputs")
        A = A[:, o]
    if inputs is not None:
        i = np.atleast_1d(np.asarray(inputs, dtype=int))
        if i.size == 0 or i.min() < 0 or i.max() >= A.shape[2]:
            raise ValueError(f"inputs {i.tolist()} out of range for {name} with {A.shape[2]} inputs")
        A = A[:, :, i]
    if combine == "rms":
        return np.sqrt(np.sum(np.abs(A) ** 2, axis=(1, 2)))
    if combine == "max":
        return np.max(np.abs(A), axis=(1, 2))
    if combine == "sigma":
        return np.linalg.svd(A, compute_uv=False)[:, 0]
    raise ValueError(f"combine must be 'rms', 'max' or 'sigma', got {combine!r}")


def peak_reduction(omega: npt.ArrayLike, H_open: npt.ArrayLike, H_closed: npt.ArrayLike, mode_freqs: npt.ArrayLike,
                   halfwidth: float = 0.1, *, outputs: Sequence[int] | None = None,
                   inputs: Sequence[int] | None = None, combine: str = "rms") -> PeakReduction:
    """Reduction of the modal peaks by control (Figs. 7.1-7.3: "at least 10:1").

    For each mode frequency ``w_i`` the largest magnitude of the open- and
    the closed-loop response in the window ``[w_i (1 - halfwidth),
    w_i (1 + halfwidth)]`` is found and their ratio returned.  The closed
    loop's largest value in the window is used (not its value at ``w_i``),
    so energy shifted to nearby frequencies counts against the controller.

    Parameters
    ----------
    omega : array_like
        Frequency grid [rad/s].
    H_open, H_closed : array_like, (nf,) or (nf, ny, nu)
        Open- and closed-loop FRD on ``omega``.
    mode_freqs : array_like
        Mode frequencies [rad/s] (e.g. the first five identified modes).
    halfwidth : float
        Relative half width of the search window (default 0.1 = +-10 %).
    outputs, inputs : sequence of int, optional
        Channels to use (default all), e.g. accelerometers 4-6 and proof
        mass 1 (Fig. 7.11).
    combine : {"rms", "max", "sigma"}
        How channels are combined per frequency: ``"rms"`` (default) the
        RMS sum ``sqrt(sum |H_ij|^2)`` of the thesis's plots ("RMS sum of
        the responses at all accelerometers", Fig. 7.5), ``"max"`` the
        largest entry, ``"sigma"`` the largest singular value.

    Returns
    -------
    PeakReduction

    Raises
    ------
    ValueError
        Bad grid, shapes that do not match it, a window containing no grid
        point, or a non-positive closed-loop peak.
    """
    w = as_frequency_grid(omega)
    mf = np.atleast_1d(np.asarray(mode_freqs, dtype=float))
    if mf.ndim != 1 or mf.size == 0 or not np.all(np.isfinite(mf)) or np.any(mf <= 0):
        raise ValueError("mode_freqs must be a non-empty 1-D sequence of positive frequencies [rad/s]")
    if not (np.isfinite(halfwidth) and 0 < halfwidth < 1):
        raise ValueError(f"halfwidth must be in (0, 1), got {halfwidth!r}")
    mo = _magnitude(H_open, w.size, "H_open", outputs, inputs, combine)
    mc = _magnitude(H_closed, w.size, "H_closed", outputs, inputs, combine)
    res = {k: np.empty(mf.size) for k in ("op", "cp", "of", "cf")}
    for i, f in enumerate(mf):
        sel = np.nonzero((w >= f * (1 - halfwidth)) & (w <= f * (1 + halfwidth)))[0]
        if sel.size == 0:
            raise ValueError(
                f"no frequency of the grid lies within +-{100 * halfwidth:.3g} % of mode "
                f"{i} at {f:.6g} rad/s (grid {w[0]:.6g}..{w[-1]:.6g} rad/s)"
            )
        jo, jc = sel[np.argmax(mo[sel])], sel[np.argmax(mc[sel])]
        res["op"][i], res["of"][i] = mo[jo], w[jo]
        res["cp"][i], res["cf"][i] = mc[jc], w[jc]
    if np.any(res["cp"] <= 0):
        raise ValueError("closed-loop peak magnitude is zero in a window: ratio undefined")
    ratio = res["op"] / res["cp"]
    amp, amp_w = np.nan, np.nan
    ok = mo > 0
    if np.any(ok):
        a = np.where(ok, mc / np.where(ok, mo, 1.0), -np.inf)
        j = int(np.argmax(a))
        amp, amp_w = float(a[j]), float(w[j])
    return PeakReduction(mode_freqs=mf, open_peak=res["op"], closed_peak=res["cp"],
                         open_peak_freq=res["of"], closed_peak_freq=res["cf"], ratio=ratio,
                         ratio_db=20 * np.log10(ratio), max_amplification=amp,
                         max_amplification_freq=amp_w)


# ---------------------------------------------------------------------------
# poles nearest the imaginary axis
# ---------------------------------------------------------------------------
@dataclass
class AxisPoles:
    """Poles nearest the stability boundary (:func:`nearest_axis_poles`).

    Attributes
    ----------
    poles : ndarray
        The poles as given (s-plane, or z-plane for discrete systems).
    s : ndarray
        Equivalent continuous poles (``s = log(z) * fs`` for discrete ones).
    frequency : ndarray
        ``|s|`` [rad/s].
    damping : ndarray
        ``-Re(s)/|s|`` (negative: unstable).
    stable : bool
        All *given* poles stable (not just the returned ones).
    """

    poles: np.ndarray
    s: np.ndarray
    frequency: np.ndarray
    damping: np.ndarray
    stable: bool


def nearest_axis_poles(sys_or_poles: control.StateSpace | control.TransferFunction | npt.ArrayLike, n: int = 5,
                       dt: float | None = None, pairs: bool = True) -> AxisPoles:
    """Closed-loop poles nearest the imaginary axis (7.2: least damped first).

    Continuous poles are ranked by largest real part; discrete (z-plane)
    poles by largest ``|z|`` and also mapped to the equivalent
    ``s = log(z)/dt`` (principal branch).

    Parameters
    ----------
    sys_or_poles : control.StateSpace or array_like
        System (continuous or discrete, poles from ``A``) or a vector of poles.
    n : int
        Number of poles (pairs) returned.
    dt : float, optional
        Sample time for a vector of z-plane poles (``None``: the vector is
        continuous; for a discrete StateSpace ``sys.dt`` is used).
    pairs : bool
        Return one pole per complex-conjugate pair (``Im >= 0``) and real poles.

    Returns
    -------
    AxisPoles
    """
    if isinstance(sys_or_poles, (control.StateSpace, control.TransferFunction)):
        s_ = control.ss(sys_or_poles)
        A = np.asarray(s_.A, float)
        p = np.linalg.eigvals(A) if A.size else np.zeros(0, complex)
        if s_.isdtime(strict=True):
            if s_.dt is True:
                raise ValueError("discrete system has an unspecified sample time (dt=True)")
            dt = float(s_.dt)
        else:
            dt = None
    else:
        p = np.atleast_1d(np.asarray(sys_or_poles)).astype(complex)
        if p.ndim != 1 or not np.all(np.isfinite(p)):
            raise ValueError("poles must be a 1-D array of finite numbers")
        if dt is not None and not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a positive sample time, got {dt!r}")
    if int(n) != n or n < 1:
        raise ValueError(f"n must be a positive integer, got {n!r}")
    if dt is None:
        s = p
        key = -p.real
        stable = bool(np.all(p.real < 0))
    else:
        with np.errstate(divide="ignore"):
            s = np.log(p) / dt
        key = -np.abs(p)
        stable = bool(np.all(np.abs(p) < 1))
    if pairs:
        keep = s.imag >= -1e-12 * (1 + np.abs(s))
        if dt is not None:
            keep = p.imag >= -1e-12 * (1 + np.abs(p))
        p, s, key = p[keep], s[keep], key[keep]
    order = np.argsort(key, kind="stable")[: int(n)]
    p, s = p[order], s[order]
    fr = np.abs(s)
    with np.errstate(invalid="ignore", divide="ignore"):
        z = np.where(fr > 0, -s.real / np.where(fr > 0, fr, 1), np.nan)
    return AxisPoles(poles=p, s=s, frequency=fr, damping=z, stable=stable)


def least_damped_near(sys_or_poles: control.StateSpace | control.TransferFunction | npt.ArrayLike, omega: float,
                      dt: float | None = None, halfwidth: float = 1.5) -> tuple[float, float]:
    """Least-damped pole within ``halfwidth`` rad/s of ``omega`` (e.g. the Str2
    mode of a docked loop, Fig. 7.11: did the controller destabilise it?).

    Parameters
    ----------
    sys_or_poles, dt
        As in :func:`nearest_axis_poles` (all poles are considered).
    omega : float
        Frequency [rad/s] of the mode looked for.
    halfwidth : float
        Window half-width [rad/s].

    Returns
    -------
    (frequency, damping) : (float, float)
        Of the least-damped pole in the window, or of the pole nearest
        ``omega`` if the window is empty.
    """
    if not (np.isfinite(omega) and omega > 0 and np.isfinite(halfwidth) and halfwidth > 0):
        raise ValueError(f"omega and halfwidth must be positive (rad/s), got {omega!r}, {halfwidth!r}")
    is_sys = isinstance(sys_or_poles, (control.StateSpace, control.TransferFunction))
    n_all = control.ss(sys_or_poles).nstates if is_sys else np.size(sys_or_poles)
    ap = nearest_axis_poles(sys_or_poles, n=max(int(n_all), 1), dt=dt)
    near = np.flatnonzero(np.abs(ap.frequency - omega) < halfwidth)
    j = near[np.argmin(ap.damping[near])] if near.size else int(np.argmin(np.abs(ap.frequency - omega)))
    return float(ap.frequency[j]), float(ap.damping[j])
