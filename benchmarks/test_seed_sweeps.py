"""Seed sweeps moved out of the unit suite (issue 12: ``make test`` within 9 min on 2 cores).

Run by hand: ``.venv/bin/python -m pytest benchmarks/test_seed_sweeps.py`` (add
``OPENBLAS_CORETYPE=Sandybridge`` or ``Nehalem`` for the other kernels).  Each test here is a test of the
unit suite run over more cases; the suite keeps the same assertions on one case (named in each test).
"""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from test_own_data import check_hint_of_too_many_modes  # noqa: E402

from cfs_support.truth.lumped_chain import chain_modal_test  # noqa: E402


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_the_hint_of_too_many_modes_works_on_every_seed(seed):
    """tests/test_own_data.py::test_the_hint_of_too_many_modes_works (seed 0 only) on the module's four seeds."""
    check_hint_of_too_many_modes(chain_modal_test(seed))
