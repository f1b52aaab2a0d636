"""``python -m cfs_book``: the book pipeline's command line (see :mod:`cfs_book.pipeline`)."""
import sys

from cfs_book.pipeline import main

sys.exit(main())
