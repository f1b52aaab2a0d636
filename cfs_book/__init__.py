"""The executable book's machinery, kept apart from the science package.

* :mod:`cfs_book.pipeline` -- papermill profiles, notebook execution and the
  Jupyter Book build (``python -m cfs_book`` or ``python -m cfs_book.pipeline``).

``cfs_support`` holds the thesis's ideas; this package only executes the
chapter notebooks that use them and renders the book.
"""
__all__: list[str] = []
