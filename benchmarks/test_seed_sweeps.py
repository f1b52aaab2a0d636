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

import test_own_data as own  # noqa: E402

SEEDS = [0, 1, 2, 3]


@pytest.mark.parametrize("seed", SEEDS)
def test_the_hint_of_too_many_modes_works_on_every_seed(seed):
    """tests/test_own_data.py::test_the_hint_of_too_many_modes_works (seed 0 only) on the module's four seeds."""
    own.check_hint_of_too_many_modes(own.noisy_test(seed))


@pytest.mark.parametrize("seed", SEEDS)
def test_poly_reference_stabilisation_sees_both_members_of_the_pair_on_every_seed(seed):
    """tests/test_own_data.py::test_poly_reference_stabilisation_sees_both_members_of_the_pair (seed 0 only)."""
    own.check_poly_reference_sees_both_members_of_the_pair(seed)


@pytest.mark.parametrize("seed", SEEDS)
def test_a_stage_at_its_evaluation_limit_is_not_converged_and_the_remedy_works_on_every_seed(seed):
    """tests/test_own_data.py::test_a_stage_at_its_evaluation_limit_is_not_converged_and_the_remedy_works (seed 0)."""
    own.check_evaluation_limit_is_not_converged_and_the_remedy_works(seed)


@pytest.mark.parametrize("seed", SEEDS)
def test_a_missing_mode_is_far_above_the_noise_floor_and_the_remedy_works_on_every_seed(seed):
    """tests/test_own_data.py::test_a_missing_mode_is_far_above_the_noise_floor_and_the_remedy_works (seed 0)."""
    own.check_missing_mode_is_far_above_the_noise_floor_and_the_remedy_works(seed)


@pytest.mark.parametrize("seed", SEEDS)
def test_wrong_form_warns_and_right_form_does_not_on_every_seed(seed):
    """tests/test_own_data.py::test_wrong_form_warns_and_right_form_does_not (seed 0 only)."""
    own.check_wrong_form_warns_and_right_form_does_not(seed)


@pytest.mark.parametrize("seed", SEEDS)
def test_output_first_layout_through_an_explicit_argument_on_every_seed(seed):
    """tests/test_own_data.py::test_output_first_layout_through_an_explicit_argument (seed 0 only)."""
    own.check_output_first_layout_through_an_explicit_argument(seed)
