"""Kernel configuration of the book's chapter executions (issue 17: figures in one house style).

``cfs_book.runner.worker_environment`` points ``IPYTHONDIR`` here, so every chapter kernel
renders its inline matplotlib figures as SVG (scalable, small with path simplification; the
house style itself is ``notebooks/matplotlibrc``) and writes no history database into the
repository.
"""
c = get_config()  # noqa: F821 - provided by IPython when it loads this file
c.InlineBackend.figure_formats = {"svg"}
c.InlineBackend.print_figure_kwargs = {"bbox_inches": "tight", "facecolor": "white"}
c.HistoryManager.enabled = False
