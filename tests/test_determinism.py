"""Tests of cfs_book.determinism: what two executions must share, on one kernel and across kernels."""
from __future__ import annotations

import copy

import pytest

from cfs_book.determinism import JSON_ROUNDING, KERNEL_FRACTION, compare_results, kernel_band, verdict_differences


def _results():
    return {"notebook": "03_identification", "profile": "quick", "claims": [
        {"id": "table_3_2.final.freq_1", "thesis": 18.85, "value": 18.8487, "rel_diff": 6.9e-05, "tol": 1e-3,
         "pass": True, "note": "ensemble median"},
        {"id": "eq_4_1.lft.max_err", "thesis": None, "value": 3.0e-14, "rel_diff": None, "tol": 1e-10,
         "pass": True, "note": "LFT against direct assembly"},
        {"id": "fig_7_3.stable", "thesis": None, "value": True, "rel_diff": None, "tol": None, "pass": True,
         "note": "closed loop stable"},
        {"id": "table_5_1.I.omega_1", "thesis": 0.5, "value": 0.53651, "rel_diff": 0.07302, "tol": 1e-3,
         "pass": True, "note": "typo in the thesis", "thesis_typo": True, "reference": 0.53652},
    ]}


def test_kernel_band_is_a_fraction_of_the_tolerance_band():
    a = _results()["claims"]
    assert kernel_band(a[0]) == pytest.approx(KERNEL_FRACTION * 1e-3 * 18.85, rel=1e-12)  # target given: tol * |thesis|
    assert kernel_band(a[1]) == pytest.approx(KERNEL_FRACTION * 1e-10, rel=1e-12)  # error measure: value <= tol
    assert kernel_band(a[3]) == pytest.approx(KERNEL_FRACTION * 1e-3 * 0.53652, rel=1e-12)  # thesis typo: the reference
    tiny = {"id": "x.y", "thesis": 1.0, "value": 1e9, "tol": 1e-30}
    assert kernel_band(tiny) == pytest.approx(JSON_ROUNDING * 1e9, rel=1e-12)  # never below the JSON's rounding
    pole = {"id": "fig_7_12.docked.max_real_pole", "thesis": None, "value": -0.13, "tol": 0.0}
    assert kernel_band(pole) == pytest.approx(KERNEL_FRACTION * 0.13, rel=1e-12)  # bound: the distance to it
    marginal = {"id": "x.free.max_real_pole", "thesis": None, "value": -1e-13, "tol": 0.0}
    assert kernel_band(marginal) < 1e-14                                # on the axis: no room at all


def test_identical_runs_compare_clean_on_either_mode():
    a = _results()
    assert compare_results(a, copy.deepcopy(a), same_kernel=True) == []
    assert compare_results(a, copy.deepcopy(a), same_kernel=False) == []
    assert verdict_differences(a, copy.deepcopy(a)) == []


def test_last_digit_changes_pass_across_kernels_but_not_on_one_kernel():
    a, b = _results(), _results()
    b["claims"][0]["value"] = 18.8487 * (1 + 3e-9)
    b["claims"][1]["value"] = 5.0e-14   # round-off level error measure, far below its tolerance
    b["claims"][3]["reference"] = 0.53652 * (1 + 1e-9)
    assert compare_results(a, b, same_kernel=False) == []
    same = compare_results(a, b, same_kernel=True)
    assert [p.split(":")[0] for p in same] == ["table_3_2.final.freq_1", "eq_4_1.lft.max_err", "table_5_1.I.omega_1"]


def test_a_value_that_moves_across_the_band_is_named():
    a, b = _results(), _results()
    b["claims"][0]["value"] = 18.8035            # the chaotic 150-iteration result of issue 11
    b["claims"][0]["rel_diff"] = 2.5e-3
    problems = compare_results(a, b, same_kernel=False)
    assert len(problems) == 1 and problems[0].startswith("table_3_2.final.freq_1: ")
    assert "rel_diff" in problems[0] and "value" in problems[0]


def test_verdict_and_targets_must_be_identical_across_kernels_notes_need_not():
    a, b = _results(), _results()
    b["claims"][2]["value"] = False
    b["claims"][2]["pass"] = False
    b["claims"][3]["thesis_typo"] = False
    b["claims"][0]["note"] = "ensemble median 18.849 (display precision)"
    problems = compare_results(a, b, same_kernel=False)
    assert [p.split(":")[0] for p in problems] == ["fig_7_3.stable", "table_5_1.I.omega_1"]
    assert "pass True -> False" in problems[0] and "value True -> False" in problems[0]
    assert "thesis_typo True -> False" in problems[1]
    assert verdict_differences(a, b) == ["fig_7_3.stable: pass True -> False"]
    assert any(p.startswith("table_3_2.final.freq_1: note") for p in compare_results(a, b, same_kernel=True))


def test_missing_and_extra_claims_are_named():
    a, b = _results(), _results()
    del b["claims"][1]
    b["claims"].append({"id": "sec_5_4.new", "thesis": None, "value": True, "rel_diff": None, "tol": None,
                        "pass": True, "note": ""})
    assert verdict_differences(a, b) == ["eq_4_1.lft.max_err: only in first", "sec_5_4.new: only in second"]
    problems = compare_results(a, b, same_kernel=False)
    assert "only in first ['eq_4_1.lft.max_err']" in problems[0] and "['sec_5_4.new']" in problems[0]
    b = _results()
    b["profile"] = "full"
    assert compare_results(a, b, same_kernel=False) == ["profile: 'quick' != 'full'"]
