"""Tests of cfs_book.nofigures: figures are built and laid out, ``plt.show()`` closes them unrendered."""
from __future__ import annotations

import matplotlib
import matplotlib.pyplot as plt

from cfs_book import nofigures


def test_show_closes_figures_that_were_built_and_laid_out():
    before = matplotlib.get_backend()
    plt.switch_backend(nofigures.BACKEND)
    try:
        fig, ax = plt.subplots()
        ax.plot([0.0, 1.0], [1.0, 0.0])
        ax.set_xlabel("frequency (Hz)")
        fig.tight_layout()                      # needs a renderer: the Agg canvas lays the text out
        assert isinstance(fig.canvas, nofigures.FigureCanvas)
        assert ax.xaxis.label.get_window_extent().width > 0
        assert plt.get_fignums() == [fig.number]
        plt.show()
        assert plt.get_fignums() == []
    finally:
        plt.close("all")
        plt.switch_backend(before)
