"""Tests of cfs_support.plotting."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from cfs_support.plotting import (  # noqa: E402
    log_frequency_axis, markdown_table, plot_frf_magnitude, plot_rms_sums, rms_sum,
)
from matplotlib.ticker import NullFormatter  # noqa: E402


def test_rms_sum_matches_definition():
    rng = np.random.default_rng(0)
    H = rng.normal(size=(5, 3, 2)) + 1j * rng.normal(size=(5, 3, 2))
    expected = [np.sqrt(np.sum(np.abs(H[k]) ** 2) / 6) for k in range(5)]
    assert np.allclose(rms_sum(H), expected)
    # a single channel's RMS sum is its magnitude
    assert np.allclose(rms_sum(H[:, :1, :1]), np.abs(H[:, 0, 0]))


def test_rms_sum_rejects_nan():
    H = np.ones((4, 2, 2), complex)
    H[1, 0, 1] = np.nan
    with pytest.raises(ValueError, match="NaN or inf"):
        rms_sum(H)


def test_plots_draw_the_data():
    w = np.linspace(1, 10, 50)
    fig, ax = plt.subplots()
    plot_frf_magnitude(ax, w, {"a": 1 / (1j * w)})
    assert np.allclose(ax.lines[0].get_ydata(), 1 / w)
    plot_rms_sums(ax, w, {"b": np.ones((50, 2, 2))})
    assert np.allclose(ax.lines[1].get_ydata(), 1.0)
    with pytest.raises(ValueError, match="expected \\(50,\\)"):
        plot_frf_magnitude(ax, w, {"bad": np.ones(49)})
    with pytest.raises(ValueError, match="strictly increasing"):
        plot_frf_magnitude(ax, w[::-1], {"a": np.ones(50)})
    plt.close(fig)


def test_markdown_table():
    t = markdown_table([["omega_1", 0.53651234, 1e-7, True]], ["q", "v", "e", "ok"], digits=4)
    assert "| omega_1 | 0.5365 | 1.000e-07 | yes |" in t
    with pytest.raises(ValueError, match="row 0 has 1 entries"):
        markdown_table([[1]], ["a", "b"])


def test_log_frequency_axis():
    fig, ax = plt.subplots()
    ax.plot([1.0, 100.0], [1.0, 2.0])
    assert log_frequency_axis(ax) is ax
    assert ax.get_xscale() == "log"
    assert isinstance(ax.xaxis.get_minor_formatter(), NullFormatter)
    log_frequency_axis(ax, xlim=(2.0, 60.0))
    assert ax.get_xlim() == pytest.approx((2.0, 60.0))
    with pytest.raises(ValueError, match="positive increasing"):
        log_frequency_axis(ax, xlim=(0.0, 60.0))
    with pytest.raises(ValueError, match="positive increasing"):
        log_frequency_axis(ax, xlim=(60.0, 2.0))
    plt.close(fig)
