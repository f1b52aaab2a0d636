"""Tests of cfs_support.results: claims, results JSON, scorecard."""
import json

import numpy as np
import pytest

from cfs_support.results import Claim, Results, load_results, rel_norm_diff, scorecard_markdown


def test_relative_claim_pass_and_fail():
    ok = Claim("table_5_1.I.omega_1", value=0.53651, thesis=0.5365, tol=1e-3)
    assert ok.passed and ok.rel_diff == pytest.approx(1e-5 / 0.5365, rel=1e-6)
    bad = Claim("table_5_1.I.omega_2", value=2.5, thesis=2.2830, tol=1e-3)
    assert not bad.passed and bad.rel_diff > 0.09


def test_error_measure_claim_without_thesis_value():
    assert Claim("fig_4_13.connection.max_err", value=1e-14, tol=1e-10).passed
    assert not Claim("fig_4_13.connection.max_err", value=1e-3, tol=1e-10).passed


def test_bool_claim():
    assert Claim("fig_7_12.docked.stable", value=np.bool_(True)).passed
    assert not Claim("fig_7_11.docked.stable", value=True, expected=False).passed


def test_bad_claims_are_refused():
    with pytest.raises(ValueError, match="does not follow"):
        Claim("omega one", value=1.0, tol=1)
    with pytest.raises(ValueError, match="NaN or inf"):
        Claim("table_5_1.I.omega_1", value=float("nan"), thesis=1.0, tol=1)
    with pytest.raises(ValueError, match="needs a tolerance"):
        Claim("table_5_1.I.omega_1", value=1.0, thesis=1.0)
    with pytest.raises(TypeError, match="real number"):
        Claim("table_5_1.I.omega_1", value="1.0", tol=1)
    r = Results("05a_sdm_coupling", "quick")
    r.claim("table_5_1.I.omega_1", 1.0, thesis=1.0, tol=0.1)
    with pytest.raises(ValueError, match="recorded twice"):
        r.claim("table_5_1.I.omega_1", 1.0, thesis=1.0, tol=0.1)


def test_results_file_round_trip_is_deterministic(tmp_path):
    def run():
        r = Results("05a_sdm_coupling", "quick")
        r.claim("table_5_1.I.omega_1", 0.1 + 0.2, thesis=0.3, tol=1e-9, note="float noise")
        r.claim("fig_5_4.exact.max_err", 3e-16, tol=1e-10)
        return r
    p1 = run().write(tmp_path / "a")
    p2 = run().write(tmp_path / "b")
    assert p1.read_text() == p2.read_text()
    data = json.loads(p1.read_text())
    assert data["notebook"] == "05a_sdm_coupling" and data["profile"] == "quick"
    assert data["claims"][0]["pass"] is True
    loaded = load_results(tmp_path / "a")
    md = scorecard_markdown(loaded)
    assert "table_5_1.I.omega_1" in md and "2 of 2 claims pass" in md


def test_scorecard_marks_failures(tmp_path):
    r = Results("04_lft_modification", "full")
    r.claim("fig_4_13.connection.max_err", 1.0, tol=1e-10, note="a | pipe")
    r.write(tmp_path)
    md = scorecard_markdown(load_results(tmp_path))
    assert "**FAIL**" in md and "0 of 1 claims pass" in md and "a \\| pipe" in md


def test_load_results_rejects_incomplete_file(tmp_path):
    (tmp_path / "x.json").write_text(json.dumps({"notebook": "x"}))
    with pytest.raises(ValueError, match="lacks the 'profile' field"):
        load_results(tmp_path)


def test_max_rel_diff():
    from cfs_support.results import max_rel_diff
    b = np.array([1.0, -4.0, 2.0])
    assert max_rel_diff(b + [0, 0, 0.4], b) == pytest.approx(0.1)
    with pytest.raises(ValueError, match="shapes"):
        max_rel_diff(np.ones(2), np.ones(3))
    with pytest.raises(ValueError, match="identically zero"):
        max_rel_diff(np.ones(2), np.zeros(2))


def test_pole_distance_pairs_close_poles_correctly():
    from cfs_support.results import pole_distance
    q = np.array([-0.01 + 5.557j, -0.01 + 5.602j, -0.02 + 9j])
    p = q[[2, 0, 1]] * (1 + 1e-9)
    assert pole_distance(p, q) == pytest.approx(1e-9, rel=1e-3)
    assert pole_distance(q + [0, 0.056j, 0], q) == pytest.approx(0.056 / abs(q[1]), rel=1e-2)
    with pytest.raises(ValueError, match="differ in size"):
        pole_distance(q[:2], q)


def test_thesis_values_file():
    from cfs_support.results import thesis_values
    t51 = thesis_values("table_5_1")
    assert len(t51["I"]["omega"]) == 2 and t51["II"]["m"] == [5.0, 7.0]
    with pytest.raises(KeyError, match="no entry 'table_9_9'"):
        thesis_values("table_9_9")


def test_thesis_typo_claims_are_judged_against_an_independent_reference():
    c = Claim("table_5_2.I.theory.omega_2", value=2.246297, thesis=2.2436, tol=1e-4,
              reference=2.246296, thesis_typo=True, note="digits transposed")
    assert c.passed and c.rel_diff > 1e-3
    bad = Claim("table_5_2.I.theory.omega_2", value=2.3, thesis=2.2436, tol=1e-4,
                reference=2.246296, thesis_typo=True, note="digits transposed")
    assert not bad.passed
    with pytest.raises(ValueError, match="needs the printed value"):
        Claim("table_5_2.I.theory.omega_2", value=2.2, thesis=2.2436, tol=1e-4, thesis_typo=True)
    r = Results("05a_sdm_coupling", "quick")
    r.claims.append(c)
    md = scorecard_markdown([r.as_dict()])
    assert "pass (thesis typo)" in md


def _two_chapter_results(tmp_path):
    a = Results("04_lft_modification", "quick")
    a.claim("fig_4_13.connection.max_err", 1.0, tol=1e-10, note="fails on purpose")
    a.claim("fig_4_11.mass.max_err", 0.0, tol=1e-10)
    a.write(tmp_path)
    b = Results("05a_sdm_coupling", "quick")
    b.claim("table_5_1.I.omega_1", 0.5365, thesis=0.5365, tol=1e-3)
    b.write(tmp_path)
    return load_results(tmp_path)


def test_scorecard_summary_by_chapter_then_failing_claims_first(tmp_path):
    from cfs_support.results import chapter_summary

    loaded = _two_chapter_results(tmp_path)
    rows = chapter_summary(loaded)
    assert [(r["notebook"], r["claims"], r["pass"], r["fail"]) for r in rows] == [
        ("04_lft_modification", 2, 1, 1), ("05a_sdm_coupling", 1, 1, 0)]
    md = scorecard_markdown(loaded)
    i_summary, i_fail, i_all = (md.index("## Summary by chapter"), md.index("## Failing claims"),
                                md.index("## Every claim, by chapter"))
    assert i_summary < i_fail < i_all
    failing_section = md[i_fail:i_all]
    assert "fig_4_13.connection.max_err" in failing_section and "fails on purpose" in failing_section
    assert "fig_4_11.mass.max_err" not in failing_section and "table_5_1.I.omega_1" not in failing_section
    assert "| **all** | | 3 | 2 | 1 |" in md


def test_every_claim_id_links_to_its_cell_with_a_valid_html_id(tmp_path):
    import re

    from cfs_support.results import claim_anchor, claim_href, claims_by_id

    loaded = _two_chapter_results(tmp_path)
    md = scorecard_markdown(loaded)
    for cid, [(stem, _)] in claims_by_id(loaded).items():
        assert f'href="{claim_href(stem, cid)}"' in md
        # a valid HTML id and CSS identifier: no '.', no spaces, starts with a letter
        assert re.fullmatch(r"[A-Za-z][A-Za-z0-9_-]*", claim_anchor(cid))
    assert claim_href("05a_sdm_coupling", "table_5_1.I.omega_1") == (
        "chapters/05a_sdm_coupling.html#claim-table_5_1-I-omega_1")


def test_claims_by_id_keeps_an_id_recorded_by_two_notebooks(tmp_path):
    from cfs_support.results import claims_by_id

    for stem in ("04_lft_modification", "05a_sdm_coupling"):
        r = Results(stem, "quick")
        r.claim("fig_4_13.connection.max_err", 0.0, tol=1.0)
        r.write(tmp_path)
    found = claims_by_id(load_results(tmp_path))
    assert [stem for stem, _ in found["fig_4_13.connection.max_err"]] == ["04_lft_modification", "05a_sdm_coupling"]


def test_claims_by_id_refuses_two_ids_with_one_anchor(tmp_path):
    from cfs_support.results import claims_by_id

    r = Results("04_lft_modification", "quick")
    r.claim("fig_4_13.a.b", 0.0, tol=1.0)
    r.claim("fig_4_13.a-b", 0.0, tol=1.0)
    r.write(tmp_path)
    with pytest.raises(ValueError, match="one HTML anchor"):
        claims_by_id(load_results(tmp_path))


def test_claim_displays_one_anchor_output_per_cell_inside_a_kernel(monkeypatch):
    """Inside a kernel each cell's claims share one display, updated in place."""
    pytest.importorskip("IPython")
    import IPython
    import IPython.display

    shown, updated = [], []

    class FakeShell:
        kernel = object()
        execution_count = 7

    shell = FakeShell()
    monkeypatch.setattr(IPython, "get_ipython", lambda: shell)
    monkeypatch.setattr(IPython.display, "display", lambda obj, display_id=None: shown.append((obj.data, display_id)))
    monkeypatch.setattr(IPython.display, "update_display",
                        lambda obj, display_id=None: updated.append((obj.data, display_id)))
    r = Results("04_lft_modification", "quick")
    r.claim("fig_4_13.a", 0.0, tol=1.0)
    r.claim("fig_4_13.b", 0.0, tol=1.0)
    shell.execution_count = 8
    r.claim("fig_4_13.c", 0.0, tol=1.0)
    assert len(shown) == 2 and len(updated) == 1
    assert updated[0][1] == shown[0][1] != shown[1][1]
    assert 'id="claim-fig_4_13-a"' in updated[0][0] and 'id="claim-fig_4_13-b"' in updated[0][0]
    assert 'id="claim-fig_4_13-c"' in shown[1][0] and "fig_4_13-a" not in shown[1][0]


def test_claim_outside_a_kernel_displays_nothing(capsys):
    r = Results("04_lft_modification", "quick")
    r.claim("fig_4_13.a", 0.0, tol=1.0)
    assert capsys.readouterr().out == ""


def test_rel_norm_diff_is_the_frobenius_relative_difference():
    b = np.array([[3.0, 0.0], [0.0, 4.0]])          # ||b||_F = 5
    a = b + np.array([[0.0, 0.3], [0.4, 0.0]])      # ||a - b||_F = 0.5
    assert rel_norm_diff(a, b) == pytest.approx(0.1, rel=1e-14)
    assert rel_norm_diff(b, b) == 0.0
    # a complex vector: the 2-norm of the entries
    assert rel_norm_diff(np.array([1j, 0.0]), np.array([0.0, 1.0])) == pytest.approx(np.sqrt(2), rel=1e-14)
    with pytest.raises(ValueError, match="shapes"):
        rel_norm_diff(np.ones(3), np.ones(2))
    with pytest.raises(ValueError, match="identically zero"):
        rel_norm_diff(np.ones(2), np.zeros(2))


def test_is_thesis_typo_needs_the_independent_reference():
    from cfs_support.results import is_thesis_typo

    # Table 5.2: printed 2.2436, computed 2.2463 (digits transposed), eig(K, M) agrees with the computation
    assert is_thesis_typo(2.2436, 2.24630, 2.246300001, tol=6e-4)
    # the computation disagrees with the reference: not a typo (the computation may be wrong)
    assert not is_thesis_typo(2.2436, 2.24630, 2.2436, tol=6e-4)
    # the printed value agrees with the computation: not a typo
    assert not is_thesis_typo(2.2463, 2.24630, 2.24630, tol=6e-4)
    with pytest.raises(ValueError, match="nonzero"):
        is_thesis_typo(0.0, 1.0, 1.0, tol=1e-3)


def test_figure_caption_shows_this_notebooks_figure_and_records_nothing(monkeypatch):
    import IPython.display

    from cfs_support.figures import figure_caption_html

    shown = []
    monkeypatch.setattr(IPython.display, "display", lambda obj, **kw: shown.append(obj))
    r = Results("04_lft_modification", "quick")
    r.figure_caption("series_chain_lft")
    assert [s.data for s in shown] == [figure_caption_html("series_chain_lft")]
    assert r.as_dict()["claims"] == []
    with pytest.raises(ValueError, match="belongs to notebook '07_docked_control'"):
        r.figure_caption("voice_coil_rms")
