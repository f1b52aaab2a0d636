"""Figures and tables in the thesis's style.

The thesis plots frequency responses as log magnitude against frequency in
rad/s, and summarises many channels by their *RMS sum* (Figs. 3.9, 5.8-5.11,
7.1): at each frequency, the root-mean-square of the magnitudes over all
channels.  These helpers draw those figures and render comparison tables as
Markdown, so that a notebook cell stays one call long.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from .validation import as_frd_array, as_frequency_grid

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["rms_sum", "plot_frf_magnitude", "plot_frf_phase", "plot_rms_sums", "log_frequency_axis",
           "markdown_table", "show_table", "plot_fi_gamma_scans", "plot_compensator_sweep"]


def rms_sum(H: npt.ArrayLike) -> np.ndarray:
    """RMS sum over channels of frequency-response data (Figs. 3.9, 7.1).

    Parameters
    ----------
    H : array_like, shape (nf, ny, nu)
        Frequency-response data.

    Returns
    -------
    ndarray, shape (nf,)
        ``sqrt(mean_ij |H_ij(w)|^2)`` at each frequency.
    """
    A = as_frd_array(H)
    return np.sqrt(np.mean(np.abs(A) ** 2, axis=(1, 2)))


def _curves(omega, curves):
    w = as_frequency_grid(omega)
    if not curves:
        raise ValueError("no curves to plot")
    out = {}
    for label, H in curves.items():
        h = np.asarray(H)
        if h.ndim != 1 or h.shape[0] != w.shape[0]:
            raise ValueError(
                f"curve {label!r} has shape {h.shape}; expected ({w.shape[0]},) on the frequency grid"
            )
        out[label] = h
    return w, out


def plot_frf_magnitude(ax: Axes, omega: npt.ArrayLike, curves: Mapping[str, npt.ArrayLike], title: str | None = None,
                       styles: Mapping[str, dict[str, Any]] | None = None, ylabel: str = "magnitude") -> Axes:
    """Log-magnitude plot of SISO responses against frequency (rad/s).

    Parameters
    ----------
    ax : matplotlib Axes
    omega : array_like, shape (nf,)
        Frequencies in rad/s.
    curves : dict
        ``{label: complex or real array of shape (nf,)}``.
    title : str, optional
    styles : dict, optional
        ``{label: dict of matplotlib keyword arguments}``.
    """
    w, cs = _curves(omega, curves)
    styles = styles or {}
    for label, h in cs.items():
        ax.semilogy(w, np.abs(h), label=label, **styles.get(label, {}))
    ax.set_xlabel("frequency (rad/s)")
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    return ax


def plot_frf_phase(ax: Axes, omega: npt.ArrayLike, curves: Mapping[str, npt.ArrayLike], title: str | None = None,
                   styles: Mapping[str, dict[str, Any]] | None = None) -> Axes:
    """Phase (degrees, wrapped to (-180, 180]) of SISO responses against frequency (Figs. 3.10, 7.4).

    Parameters
    ----------
    ax : matplotlib Axes
    omega : array_like, shape (nf,)
        Frequencies in rad/s.
    curves : dict
        ``{label: complex array of shape (nf,)}``.
    title : str, optional
    styles : dict, optional
        ``{label: dict of matplotlib keyword arguments}``.

    Returns
    -------
    matplotlib Axes
    """
    w, cs = _curves(omega, curves)
    styles = styles or {}
    for label, h in cs.items():
        ax.plot(w, np.degrees(np.angle(h)), label=label, **styles.get(label, {}))
    ax.set_xlabel("frequency (rad/s)")
    ax.set_ylabel("phase (deg)")
    ax.set_ylim(-185, 185)
    if title:
        ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return ax


def plot_rms_sums(ax: Axes, omega: npt.ArrayLike, frds: Mapping[str, npt.ArrayLike], title: str | None = None,
                  styles: Mapping[str, dict[str, Any]] | None = None) -> Axes:
    """RMS sums (:func:`rms_sum`) of several MIMO data sets on one log axis (Figs. 3.9, 5.8-5.11).

    Parameters
    ----------
    ax : matplotlib Axes
    omega : array_like, shape (nf,)
        Frequencies in rad/s.
    frds : dict
        ``{label: FRD array of shape (nf, ny, nu)}``.
    title : str, optional
    styles : dict, optional
        ``{label: dict of matplotlib keyword arguments}``.

    Returns
    -------
    matplotlib Axes
    """
    return plot_frf_magnitude(ax, omega, {k: rms_sum(v) for k, v in frds.items()},
                              title=title, styles=styles, ylabel="RMS sum of magnitudes")


def log_frequency_axis(ax: Axes, xlim: tuple[float, float] | None = None) -> Axes:
    """Logarithmic frequency axis in the style of the thesis's Chapter 7 plots (Figs. 7.1-7.13).

    Sets the x scale to log and hides the minor tick labels (the log
    decades 1, 10, 100 rad/s stay labelled, the crowded 2-9 labels do not).

    Parameters
    ----------
    ax : matplotlib Axes
    xlim : (float, float), optional
        Frequency range [rad/s] to show.

    Returns
    -------
    matplotlib Axes
        ``ax``.

    Raises
    ------
    ValueError
        ``xlim`` not two positive increasing frequencies.
    """
    from matplotlib.ticker import NullFormatter

    if xlim is not None:
        lo, hi = (float(v) for v in xlim)
        if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
            raise ValueError(f"xlim must be two positive increasing frequencies, got {xlim!r}")
    ax.set_xscale("log")
    ax.xaxis.set_minor_formatter(NullFormatter())
    if xlim is not None:
        ax.set_xlim(lo, hi)
    return ax


def _cell(x, digits):
    if isinstance(x, (bool, np.bool_)):
        return "yes" if x else "no"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, (float, np.floating)):
        if not np.isfinite(x):
            return str(x)
        if x != 0 and (abs(x) < 1e-3 or abs(x) >= 1e5):
            return f"{x:.{digits - 1}e}"
        return f"{x:.{digits}g}"
    return "--" if x is None else str(x)


def markdown_table(rows: Sequence[Sequence[Any]], columns: Sequence[str], digits: int = 5) -> str:
    """A Markdown table (str) from a list of row sequences.

    Parameters
    ----------
    rows : list of sequence
        One sequence per row, ``len(columns)`` entries each.
    columns : list of str
        Column headers.
    digits : int
        Significant digits for floats.
    """
    columns = list(columns)
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for i, r in enumerate(rows):
        r = list(r)
        if len(r) != len(columns):
            raise ValueError(f"row {i} has {len(r)} entries; the table has {len(columns)} columns")
        lines.append("| " + " | ".join(_cell(x, digits).replace("|", "\\|") for x in r) + " |")
    return "\n".join(lines)


def show_table(rows: Sequence[Sequence[Any]], columns: Sequence[str], digits: int = 5,
               caption: str | None = None) -> None:
    """Display :func:`markdown_table` in a notebook (rendered by the book).

    Parameters
    ----------
    rows, columns, digits
        As in :func:`markdown_table`.
    caption : str, optional
        Bold caption above the table (e.g. "Table 3.2 -- ...").
    """
    from IPython.display import Markdown, display

    text = markdown_table(rows, columns, digits)
    if caption:
        text = f"**{caption}**\n\n" + text
    display(Markdown(text))


# ---------------------------------------------------------------------------
# Appendix i figures
# ---------------------------------------------------------------------------
def plot_fi_gamma_scans(axes: Sequence[Axes], scans: Mapping[str, tuple[float, Any, Any]],
                        ratio: npt.ArrayLike, above: npt.ArrayLike) -> Sequence[Axes]:
    """The Fig. i.1 Hamiltonian and its ``X_inf`` against ``gamma`` (Appendix i, i.2).

    Left: ``min |Re lambda(H_X)|`` against ``gamma/gamma_FI`` (imaginary-axis
    eigenvalues drawn at 1e-17); middle and right: ``||X_inf||_2`` and
    ``lambda_min(X_inf)`` against ``gamma/gamma_FI - 1`` where ``X_inf`` is
    admissible.

    Parameters
    ----------
    axes : sequence of three matplotlib Axes
    scans : dict
        ``{structure: (gamma_FI, scan over gamma_FI * ratio, scan over
        gamma_FI * (1 + above))}``, the scans as returned by
        :func:`cfs_support.fullinfo.fi_gamma_scan` (attributes
        ``axis_distance``, ``x_norm``, ``x_min_eig``, ``admissible``).
    ratio, above : array_like
        The ``gamma/gamma_FI`` and ``gamma/gamma_FI - 1`` grids of the scans.

    Returns
    -------
    sequence of Axes
        ``axes``.

    Raises
    ------
    ValueError
        Not three axes, or no scans.
    """
    if len(axes) != 3:
        raise ValueError(f"plot_fi_gamma_scans needs three axes, got {len(axes)}")
    if not scans:
        raise ValueError("no scans to plot")
    ratio, above = np.asarray(ratio), np.asarray(above)
    for k, (name, (_, far, near)) in enumerate(scans.items()):
        c = f"C{k}"
        axes[0].semilogy(ratio, np.maximum(far.axis_distance, 1e-17), c, label=name)
        ok = near.admissible
        axes[1].loglog(above[ok], near.x_norm[ok], c, label=name)
        axes[2].semilogx(above[ok], near.x_min_eig[ok], c, label=name)
    axes[0].axvline(1.0, color="k", ls="--", lw=1)
    axes[0].set_xlabel(r"$\gamma/\gamma_{FI}$")
    axes[0].set_ylabel(r"$\min|\mathrm{Re}\,\lambda(H_X)|$")
    axes[1].set_ylabel(r"$\|X_\infty\|_2$")
    axes[2].set_ylabel(r"$\lambda_{\min}(X_\infty)$")
    for ax in axes[1:]:
        ax.set_xlabel(r"$\gamma/\gamma_{FI} - 1$")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8)
    return axes


def plot_compensator_sweep(axes: Sequence[Axes], sweep: Any, gamma_opt: float, gamma_lo: float,
                           top: float = 30.0) -> Sequence[Axes]:
    """Closed-loop norms of the three compensators of Appendix i.4 and the coupling indicator.

    Left: ``||T_zw||_inf / gamma`` of the central controller, the separated
    one (``Z = I``) and the one from eq. (i.21) as derived, against
    ``gamma/gamma_opt`` (unstable closed loops as open markers at ``top``);
    right: ``rho(X_inf Y_inf)/gamma^2``.  The coupling window
    ``[gamma_lo, gamma_opt]`` is shaded on both.

    Parameters
    ----------
    axes : sequence of two matplotlib Axes
    sweep : CompensatorSweep
        From :func:`cfs_support.fullinfo.compensator_sweep` (attributes
        ``gamma``, ``central``, ``separated``, ``variational``, ``rho``).
    gamma_opt : float
        The optimal level (> 0).
    gamma_lo : float
        ``max(gamma_FI, gamma_OE)``, the lower end of the window (> 0).
    top : float
        Height at which unstable closed loops are drawn.

    Returns
    -------
    sequence of Axes
        ``axes``.

    Raises
    ------
    ValueError
        Not two axes, or non-positive levels.
    """
    if len(axes) != 2:
        raise ValueError(f"plot_compensator_sweep needs two axes, got {len(axes)}")
    if not (gamma_opt > 0 and gamma_lo > 0 and top > 0):
        raise ValueError(f"gamma_opt, gamma_lo and top must be positive, got {gamma_opt}, {gamma_lo}, {top}")
    x = sweep.gamma / gamma_opt
    ax = axes[0]
    for vals, style, label in ((sweep.central, "C0o-", r"central controller (with $Z_\infty$)"),
                               (sweep.separated, "C1s-", r"separated ($Z = I$)"),
                               (sweep.variational, "C2^-", "(i.21) as derived")):
        r = vals / sweep.gamma
        fin = np.isfinite(r)
        ax.semilogy(x[fin], r[fin], style, ms=3, label=label)
        ax.semilogy(x[~fin], np.full((~fin).sum(), top), style[:3], ls="none", ms=5, mfc="none")
    ax.axhline(1.0, color="k", lw=1)
    ax.axvspan(gamma_lo / gamma_opt, 1.0, color="C3", alpha=0.12, label="coupling window")
    ax.text(x[-1], top * 0.8, "unstable closed loops plotted at the top", ha="right", va="top", fontsize=8)
    ax.set_xlabel(r"$\gamma/\gamma_{opt}$")
    ax.set_ylabel(r"closed-loop $\|T_{zw}\|_\infty / \gamma$")
    ax.set_ylim(0.5, 1.5 * top)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="center right")
    ax = axes[1]
    ax.semilogy(x, sweep.rho, "C4")
    ax.axhline(1.0, color="k", lw=1)
    ax.axvspan(gamma_lo / gamma_opt, 1.0, color="C3", alpha=0.12)
    ax.set_xlabel(r"$\gamma/\gamma_{opt}$")
    ax.set_ylabel(r"$\rho(X_\infty Y_\infty)/\gamma^2$")
    ax.grid(True, which="both", alpha=0.3)
    return axes


# ---------------------------------------------------------------------------
# Chapter 7 figures: magnitude on a log frequency axis, mu curves, time series
# (kept self-contained at the end of the file; appended for notebook 07)
# ---------------------------------------------------------------------------
__all__ += ["plot_log_magnitude", "plot_mu_curves", "plot_time_series"]


def plot_log_magnitude(ax: Axes, omega: npt.ArrayLike, curves: Mapping[str, npt.ArrayLike], title: str | None = None,
                       styles: Mapping[str, dict[str, Any]] | None = None, ylabel: str = "magnitude",
                       xlim: tuple[float, float] | None = None) -> Axes:
    """Log-log magnitude plot in the style of the Chapter 7 figures (Figs. 7.1-7.13).

    :func:`plot_frf_magnitude` followed by :func:`log_frequency_axis`.

    Parameters
    ----------
    ax : matplotlib Axes
    omega : array_like, shape (nf,)
        Frequencies in rad/s.
    curves : dict
        ``{label: complex or real array of shape (nf,)}``.
    title : str, optional
    styles : dict, optional
        ``{label: dict of matplotlib keyword arguments}``.
    ylabel : str
    xlim : (float, float), optional
        Frequency range [rad/s] to show.

    Returns
    -------
    matplotlib Axes
        ``ax``.
    """
    plot_frf_magnitude(ax, omega, curves, title=title, styles=styles, ylabel=ylabel)
    return log_frequency_axis(ax, xlim=xlim)


def plot_mu_curves(ax: Axes, omega: npt.ArrayLike, curves: Mapping[str, npt.ArrayLike], title: str | None = None,
                   styles: Mapping[str, dict[str, Any]] | None = None, ylabel: str = "μ upper bound") -> Axes:
    """μ bounds against frequency on a log frequency axis (6.5.4; the docking-block comparison of 7.3.2).

    Parameters
    ----------
    ax : matplotlib Axes
    omega : array_like, shape (nf,)
        Frequencies in rad/s.
    curves : dict
        ``{label: real array of shape (nf,)}`` (linear scale).
    title : str, optional
    styles : dict, optional
        ``{label: dict of matplotlib keyword arguments}``.
    ylabel : str

    Returns
    -------
    matplotlib Axes
        ``ax``.
    """
    w, cs = _curves(omega, curves)
    styles = styles or {}
    for label, h in cs.items():
        ax.semilogx(w, np.real(h), label=label, **styles.get(label, {}))
    ax.set_xlabel("frequency (rad/s)")
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.3)
    if title:
        ax.set_title(title)
    ax.legend(fontsize="small")
    return ax


def plot_time_series(axes: Sequence[Axes], series: Mapping[str, tuple[npt.ArrayLike, npt.ArrayLike]],
                     ylabels: Sequence[str], title: str | None = None, event_time: float | None = None,
                     lw: float = 0.7) -> Sequence[Axes]:
    """Time histories of several runs, one channel per axis (the docking simulation of 7.3.2).

    Parameters
    ----------
    axes : sequence of matplotlib Axes
        One per channel, top to bottom (the last one gets the time label).
    series : dict
        ``{label: (t, Y)}`` with ``t`` of shape (nt,) and ``Y`` of shape
        (nt, len(axes)): column ``k`` is drawn on ``axes[k]``.
    ylabels : sequence of str
        One per axis.
    title : str, optional
        Title of the first axis.
    event_time : float, optional
        Time [s] marked by a dashed vertical line on every axis (e.g. the docking).
    lw : float
        Line width.

    Returns
    -------
    sequence of matplotlib Axes
        ``axes``.

    Raises
    ------
    ValueError
        No series, a ``ylabels`` of the wrong length, or a series whose
        shape does not fit.
    """
    axes = list(axes)
    if not series:
        raise ValueError("no time series to plot")
    if len(ylabels) != len(axes):
        raise ValueError(f"{len(ylabels)} y labels for {len(axes)} axes")
    for label, (t, Y) in series.items():
        t, Y = np.asarray(t, dtype=float), np.asarray(Y)
        if Y.ndim == 1:
            Y = Y[:, None]
        if t.ndim != 1 or Y.shape != (t.size, len(axes)):
            raise ValueError(f"series {label!r}: Y has shape {Y.shape}; expected ({t.size}, {len(axes)})")
        for k, ax in enumerate(axes):
            ax.plot(t, Y[:, k], lw=lw, label=label)
    for ax, name in zip(axes, ylabels):
        if event_time is not None:
            ax.axvline(event_time, color="k", ls="--", lw=0.8)
        ax.set_ylabel(name)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small", loc="upper left")
    axes[-1].set_xlabel("time (s)")
    if title:
        axes[0].set_title(title)
    return axes
