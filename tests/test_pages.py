"""Tests of cfs_book.pages: the errata and conclusions pages, generated from data files and results."""
from __future__ import annotations

import pytest
import yaml

from cfs_book import pages
from cfs_support.results import Results, claim_href, load_results


def _results(tmp_path, failing=()):
    r = Results("05a_sdm_coupling", "quick")
    r.claim("table_5_2.I.theory.omega_2", 2.2463, thesis=2.2436, tol=1e-4, reference=2.2463, thesis_typo=True,
            note="printed digits transposed")
    r.claim("fig_4_5.series_lft.frf_max_rel_err", 1.0 if "fig_4_5.series_lft.frf_max_rel_err" in failing else 0.0,
            tol=1e-12)
    r.claim("sec_5_6.ordering.case1_worse_than_case2", "sec_5_6.ordering.case1_worse_than_case2" not in failing)
    r.write(tmp_path)
    return load_results(tmp_path)


def _errata(tmp_path, claims):
    f = tmp_path / "errata.yaml"
    f.write_text(yaml.safe_dump({"errata": [{
        "id": "table-5-2", "title": "Table 5.2", "where": {"section": "5.4", "items": ["Table 5.2"]},
        "printed": "the second frequency", "finding": "digits transposed", "book_uses": "the computed value",
        "claims": list(claims)}]}))
    return pages.load_errata(f)


def test_the_data_files_load_and_name_claims():
    errata = pages.load_errata()
    assert len(errata) >= 8 and pages.errata_claim_ids(errata)
    conclusions = pages.load_conclusions()
    assert [s["id"] for s in conclusions["sections"]] == ["8.1.1", "8.1.2", "8.1.3", "8.1.4"]
    assert conclusions["further_work"] and pages.conclusions_claim_ids(conclusions)


def test_errata_page_shows_computed_evidence_linked_to_its_cell(tmp_path):
    res = _results(tmp_path / "r")
    md = pages.errata_markdown(_errata(tmp_path, ["table_5_2.I.theory.omega_2"]), res)
    assert claim_href("05a_sdm_coupling", "table_5_2.I.theory.omega_2") in md
    assert "2.2436" in md and "2.2463" in md      # the printed value and the computed one, from the results
    assert "(thesis typo)" in md and "(erratum-table-5-2)=" in md


def test_errata_naming_an_unknown_claim_is_an_error(tmp_path):
    res = _results(tmp_path / "r")
    with pytest.raises(ValueError, match="no_such.claim"):
        pages.errata_markdown(_errata(tmp_path, ["table_9_9.no_such.claim"]), res)


def test_errata_file_checks(tmp_path):
    f = tmp_path / "e.yaml"
    f.write_text(yaml.safe_dump({"errata": [{"id": "x", "title": "t"}]}))
    with pytest.raises(ValueError, match="lacks"):
        pages.load_errata(f)
    f.write_text(yaml.safe_dump({"errata": [{"id": "Bad Id", "title": "t", "where": {}, "printed": "",
                                             "finding": "", "book_uses": "", "claims": ["a.b"]}]}))
    with pytest.raises(ValueError, match="lower-case"):
        pages.load_errata(f)
    f.write_text(yaml.safe_dump({"errata": [{"id": "x", "title": "t", "where": {}, "printed": "",
                                             "finding": "", "book_uses": "", "claims": []}]}))
    with pytest.raises(ValueError, match="names no claim"):
        pages.load_errata(f)


@pytest.mark.parametrize("records, extends, verdict", [
    ([], False, "not checked"),
    ([{"pass": True}, {"pass": True}], False, "confirmed"),
    ([{"pass": True}, {"pass": True}], True, "extended"),
    ([{"pass": True}, {"pass": False}], True, "not reproduced"),
])
def test_statement_verdict(records, extends, verdict):
    assert pages.statement_verdict(records, extends) == verdict


def _conclusions(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text(yaml.safe_dump({"sections": [{"id": "8.1.2", "title": "Modification", "statements": [
        {"text": "LFT assembly is exact", "claims": ["fig_4_5.series_lft.frf_max_rel_err"]},
        {"text": "Case 1 is worse than Case 2", "claims": ["sec_5_6.ordering.case1_worse_than_case2"]},
        {"text": "a typo found", "claims": ["fig_4_5.series_lft.frf_max_rel_err"], "extends": "more",
         "extra_claims": ["table_5_2.I.theory.omega_2"]},
    ]}], "further_work": [{"text": "tracking", "done": "not studied", "claims": []}]}))
    return pages.load_conclusions(f)


def test_conclusions_verdicts_follow_the_results(tmp_path):
    ok = pages.conclusions_markdown(_conclusions(tmp_path), _results(tmp_path / "ok"))
    assert ok.count("verdict-confirmed") == 2 and ok.count("verdict-extended") == 1
    assert "verdict-not-reproduced\"" not in ok
    bad = pages.conclusions_markdown(_conclusions(tmp_path),
                                     _results(tmp_path / "bad", failing=["sec_5_6.ordering.case1_worse_than_case2"]))
    assert bad.count('class="verdict verdict-not-reproduced"') == 1
    assert "Failing: " + '<a class="claim-link"' in bad
    assert "## 8.2 Directions for further work" in bad and "not studied" in bad


def test_conclusions_extending_without_measuring_is_refused(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text(yaml.safe_dump({"sections": [{"id": "8.1.1", "title": "x", "statements": [
        {"text": "t", "claims": ["a.b"], "extends": "more"}]}]}))
    with pytest.raises(ValueError, match="extra_claims"):
        pages.load_conclusions(f)
