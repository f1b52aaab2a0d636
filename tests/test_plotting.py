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


def test_fi_gamma_scan_and_compensator_sweep_figures_draw_their_data():
    from types import SimpleNamespace

    from cfs_support.plotting import plot_compensator_sweep, plot_fi_gamma_scans

    ratio, above = np.array([0.5, 1.0, 2.0]), np.array([1e-3, 1e-2, 1e-1])
    far = SimpleNamespace(axis_distance=np.array([0.0, 1e-3, 1e-1]))
    near = SimpleNamespace(axis_distance=np.ones(3), admissible=np.array([False, True, True]),
                           x_norm=np.array([np.nan, 5.0, 2.0]), x_min_eig=np.array([np.nan, 0.1, 0.2]))
    fig, axes = plt.subplots(1, 3)
    plot_fi_gamma_scans(axes, {"chain": (1.0, far, near)}, ratio, above)
    # an imaginary-axis eigenvalue (distance 0) is drawn at 1e-17, not dropped
    assert np.allclose(axes[0].lines[0].get_ydata(), [1e-17, 1e-3, 1e-1])
    # only the admissible X_inf are drawn
    assert np.allclose(axes[1].lines[0].get_xdata(), [1e-2, 1e-1])
    assert np.allclose(axes[2].lines[0].get_ydata(), [0.1, 0.2])
    with pytest.raises(ValueError, match="three axes"):
        plot_fi_gamma_scans(axes[:2], {"chain": (1.0, far, near)}, ratio, above)
    plt.close(fig)

    sweep = SimpleNamespace(gamma=np.array([1.0, 2.0, 4.0]), central=np.array([np.inf, 1.5, 2.0]),
                            separated=np.array([np.inf, np.inf, 3.0]), variational=np.full(3, np.inf),
                            rho=np.array([2.0, 0.5, 0.1]))
    fig, axes = plt.subplots(1, 2)
    plot_compensator_sweep(axes, sweep, gamma_opt=2.0, gamma_lo=1.0, top=30.0)
    # finite norms drawn as norm/gamma against gamma/gamma_opt; unstable ones at the top
    assert np.allclose(axes[0].lines[0].get_xdata(), [1.0, 2.0])
    assert np.allclose(axes[0].lines[0].get_ydata(), [0.75, 0.5])
    assert np.allclose(axes[0].lines[1].get_ydata(), [30.0])
    assert np.allclose(axes[1].lines[0].get_ydata(), sweep.rho)
    with pytest.raises(ValueError, match="positive"):
        plot_compensator_sweep(axes, sweep, gamma_opt=0.0, gamma_lo=1.0)
    plt.close(fig)


def test_chapter7_figure_helpers_draw_their_data():
    from cfs_support.plotting import plot_log_magnitude, plot_mu_curves, plot_time_series

    w = np.geomspace(1.0, 100.0, 30)
    fig, axs = plt.subplots(4, 1)
    plot_log_magnitude(axs[0], w, {"a": 1 / (1j * w + 1)}, xlim=(2.0, 50.0), title="t")
    assert axs[0].get_xscale() == "log" and axs[0].get_yscale() == "log"
    assert axs[0].get_xlim() == pytest.approx((2.0, 50.0))
    np.testing.assert_allclose(axs[0].lines[0].get_ydata(), np.abs(1 / (1j * w + 1)))
    plot_mu_curves(axs[1], w, {"mu": np.linspace(0.1, 0.9, 30)}, styles={"mu": {"ls": "--"}})
    assert axs[1].get_xscale() == "log" and axs[1].lines[0].get_linestyle() == "--"
    np.testing.assert_allclose(axs[1].lines[0].get_ydata(), np.linspace(0.1, 0.9, 30))
    t = np.linspace(0.0, 1.0, 11)
    plot_time_series(axs[2:], {"run": (t, np.column_stack([t, 2 * t]))}, ("y1", "y2"), event_time=0.5)
    np.testing.assert_allclose(axs[3].lines[0].get_ydata(), 2 * t)
    assert axs[3].get_xlabel() == "time (s)" and axs[2].get_ylabel() == "y1"
    with pytest.raises(ValueError, match="expected"):
        plot_time_series(axs[2:], {"bad": (t, t[:5])}, ("y1", "y2"))
    with pytest.raises(ValueError, match="y labels"):
        plot_time_series(axs[2:], {"run": (t, np.column_stack([t, t]))}, ("y1",))
    plt.close(fig)
