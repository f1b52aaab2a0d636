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
           "markdown_table", "show_table"]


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
