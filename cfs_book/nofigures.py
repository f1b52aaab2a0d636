"""A matplotlib backend that draws nothing: for executions whose figures nobody looks at.

The determinism check (:mod:`cfs_book.determinism`) executes every notebook a
second time, under another OpenBLAS kernel, and compares only the results
JSON; the book is built from the first execution.  Rendering the second
execution's figures to SVG would cost CPU and show nobody anything, so that
execution's kernel runs with ``MPLBACKEND=module://cfs_book.nofigures``
(:data:`BACKEND`, set by :func:`cfs_book.runner.worker_environment` for a job
with ``figures=False``): every figure is still built -- the plotting calls run,
as do ``tight_layout`` and anything else that lays a figure out with the Agg
renderer -- but ``plt.show()`` closes the figures instead of rendering them,
and no image goes into the executed notebook.

Usage: ``MPLBACKEND=module://cfs_book.nofigures`` in the environment of the
kernel (the variable takes precedence over the kernel's inline default).
"""
from __future__ import annotations

from typing import Any

from matplotlib.backend_bases import FigureManagerBase
from matplotlib.backends.backend_agg import FigureCanvasAgg

__all__ = ["BACKEND", "FigureCanvas", "FigureManager", "show"]

#: The value of ``MPLBACKEND`` that selects this backend.
BACKEND = "module://cfs_book.nofigures"

#: Figures are laid out with the Agg canvas (so text extents and tight layouts are computed as usual).
FigureCanvas = FigureCanvasAgg
#: A manager that opens no window.
FigureManager = FigureManagerBase


def show(*args: Any, **kwargs: Any) -> None:
    """Close every open figure without rendering it (what ``plt.show()`` does under this backend).

    Parameters
    ----------
    *args, **kwargs
        Accepted and ignored, as pyplot passes ``block=`` and the like.
    """
    import matplotlib.pyplot as plt

    plt.close("all")
