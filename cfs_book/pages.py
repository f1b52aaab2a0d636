"""Book pages generated from data files and the results JSON: errata and conclusions.

Nothing on these pages is typed: the data files say *which* claims bear on
an erratum or a conclusion, and the pages show what the build computed for
them (value, the thesis's printed value from the claim record, pass/fail),
each claim linked to the notebook cell that computed it
(:func:`cfs_support.results.claim_href`).

* ``data/errata.yaml`` -> ``errata.md`` (:func:`errata_markdown`): each
  misprint or contradiction of the thesis, where it is, the computed
  evidence and what the book uses instead.
* ``data/conclusions.yaml`` -> ``conclusions.md``
  (:func:`conclusions_markdown`): the statements of 8.1.1-8.1.4, each with
  its verdict computed from its claims (:func:`statement_verdict`), and the
  directions for further work of 8.2 with what this edition did.

A claim id that no notebook of the build records is an error
(:class:`ValueError` naming it), so the book does not build with a dangling
reference.
"""
from __future__ import annotations

import html
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from cfs_support.results import chapter_title, claim_link_html, claims_by_id, format_value

__all__ = [
    "DATA", "ERRATA_FILE", "CONCLUSIONS_FILE", "CALIBRATION_TARGETS_FILE", "VERDICTS",
    "load_errata", "load_conclusions", "errata_claim_ids", "conclusions_claim_ids", "missing_claims",
    "statement_verdict", "errata_markdown", "conclusions_markdown",
]

DATA = Path(__file__).resolve().parent.parent / "data"
ERRATA_FILE = DATA / "errata.yaml"
CONCLUSIONS_FILE = DATA / "conclusions.yaml"
CALIBRATION_TARGETS_FILE = DATA / "calibration_targets.yaml"

#: The verdicts of a conclusion statement, in the order the page counts them.
VERDICTS = ("confirmed", "extended", "not reproduced", "not checked")

_SLUG = re.compile(r"^[a-z0-9][a-z0-9-]*$")
_ERRATUM_FIELDS = ("id", "title", "where", "printed", "finding", "book_uses", "claims")


def load_errata(path: str | os.PathLike = ERRATA_FILE) -> list[dict[str, Any]]:
    """Read and check ``data/errata.yaml``.

    Parameters
    ----------
    path : path-like
        The errata file.

    Returns
    -------
    list of dict
        The entries, in file order.

    Raises
    ------
    ValueError
        If an entry lacks a field, has a bad or repeated id, or names no claim.
    """
    data = yaml.safe_load(Path(path).read_text()) or {}
    entries = data.get("errata")
    if not isinstance(entries, list) or not entries:
        raise ValueError(f"{path}: no 'errata' list")
    seen = set()
    for i, e in enumerate(entries):
        missing = [f for f in _ERRATUM_FIELDS if f not in (e or {})]
        if missing:
            raise ValueError(f"{path}: erratum #{i + 1} ({(e or {}).get('id', '?')}) lacks {missing}")
        if not isinstance(e["id"], str) or not _SLUG.match(e["id"]):
            raise ValueError(f"{path}: erratum id {e['id']!r} must be lower-case letters, digits and '-'")
        if e["id"] in seen:
            raise ValueError(f"{path}: erratum id {e['id']!r} repeated")
        seen.add(e["id"])
        if not isinstance(e["claims"], list) or not e["claims"]:
            raise ValueError(f"{path}: erratum {e['id']!r} names no claim: its evidence must be computed")
    return entries


def load_conclusions(path: str | os.PathLike = CONCLUSIONS_FILE) -> dict[str, Any]:
    """Read and check ``data/conclusions.yaml``.

    Parameters
    ----------
    path : path-like
        The conclusions file.

    Returns
    -------
    dict
        ``{"sections": [...], "further_work": [...]}``.

    Raises
    ------
    ValueError
        If a section or statement lacks its fields, or an ``extends`` statement
        has no ``extra_claims``.
    """
    data = yaml.safe_load(Path(path).read_text()) or {}
    sections = data.get("sections")
    if not isinstance(sections, list) or not sections:
        raise ValueError(f"{path}: no 'sections' list")
    for s in sections:
        for f in ("id", "title", "statements"):
            if f not in s:
                raise ValueError(f"{path}: a section lacks {f!r}")
        for st in s["statements"]:
            if "text" not in st:
                raise ValueError(f"{path}: a statement of {s['id']} lacks 'text'")
            if not isinstance(st.get("claims", []), list):
                raise ValueError(f"{path}: claims of a statement of {s['id']} must be a list")
            if st.get("extends") and not st.get("extra_claims"):
                raise ValueError(f"{path}: a statement of {s['id']} says it extends the thesis but names "
                                 "no extra_claims that measure it")
    for fw in data.get("further_work", []) or []:
        if "text" not in fw or "done" not in fw:
            raise ValueError(f"{path}: a further-work item needs 'text' and 'done'")
    data.setdefault("further_work", [])
    return data


def errata_claim_ids(errata: Sequence[Mapping[str, Any]]) -> list[str]:
    """Every claim id the errata name, in order, without repeats.

    Parameters
    ----------
    errata : sequence of dict
        From :func:`load_errata`.

    Returns
    -------
    list of str
    """
    return list(dict.fromkeys(c for e in errata for c in e["claims"]))


def conclusions_claim_ids(conclusions: Mapping[str, Any]) -> list[str]:
    """Every claim id the conclusions name (statements, extensions, further work), without repeats.

    Parameters
    ----------
    conclusions : dict
        From :func:`load_conclusions`.

    Returns
    -------
    list of str
    """
    ids = []
    for s in conclusions["sections"]:
        for st in s["statements"]:
            ids += list(st.get("claims", [])) + list(st.get("extra_claims", []) or [])
    for fw in conclusions.get("further_work", []):
        ids += list(fw.get("claims", []) or [])
    return list(dict.fromkeys(ids))


def missing_claims(ids: Iterable[str], results: list[dict]) -> list[str]:
    """The ids among ``ids`` that no notebook of ``results`` records.

    Parameters
    ----------
    ids : iterable of str
    results : list of dict
        As returned by :func:`cfs_support.results.load_results`.

    Returns
    -------
    list of str
    """
    known = claims_by_id(results)
    return [i for i in ids if i not in known]


def _require(ids: Iterable[str], results: list[dict], what: str) -> dict[str, list[tuple[str, dict]]]:
    known = claims_by_id(results)
    missing = [i for i in ids if i not in known]
    if missing:
        raise ValueError(f"{what} names claim ids that no notebook of this build records: {missing}")
    return known


def statement_verdict(claims: Sequence[Mapping[str, Any]], extends: bool = False) -> str:
    """The verdict of one conclusion statement from its claim records.

    Parameters
    ----------
    claims : sequence of dict
        The results-JSON records of the statement's claims (and of its extra
        claims, if it extends the thesis).
    extends : bool
        The book measures something the thesis did not.

    Returns
    -------
    str
        ``"not checked"`` (no claims), ``"not reproduced"`` (any fails),
        ``"extended"`` (all pass and ``extends``) or ``"confirmed"``.
    """
    if not claims:
        return "not checked"
    if not all(bool(c["pass"]) for c in claims):
        return "not reproduced"
    return "extended" if extends else "confirmed"


def _badge(verdict: str) -> str:
    cls = verdict.replace(" ", "-")
    return f'<span class="verdict verdict-{cls}">{html.escape(verdict)}</span>'


def _pass(c: Mapping[str, Any]) -> str:
    mark = "pass" if c["pass"] else "**FAIL**"
    if c.get("thesis_typo"):
        mark += " (thesis typo)"
    return mark


def _records(ids: Iterable[str], known: Mapping[str, list[tuple[str, dict]]]) -> list[tuple[str, str, dict]]:
    """(id, stem, record) of every record of ``ids`` (an id recorded by two notebooks gives two)."""
    return [(cid, stem, c) for cid in ids for stem, c in known[cid]]


def _all_pass(ids: Iterable[str], known: Mapping[str, list[tuple[str, dict]]]) -> bool:
    return all(bool(c["pass"]) for _, _, c in _records(ids, known))


def _claim_table(ids: Sequence[str], known: Mapping[str, list[tuple[str, dict]]], prefix: str) -> list[str]:
    lines = ["| claim | chapter | thesis | computed | tol | pass |", "|---|---|---|---|---|---|"]
    for cid, stem, c in _records(ids, known):
        lines.append(f"| {claim_link_html(stem, cid, prefix)} | {chapter_title(stem)} | {format_value(c['thesis'])} | "
                     f"{format_value(c['value'])} | {format_value(c['tol'])} | {_pass(c)} |")
    return lines


def _text(s: object) -> str:
    return " ".join(str(s).split())


def _calibration_targets(path: str | os.PathLike) -> dict[str, dict]:
    p = Path(path)
    if not p.exists():
        return {}
    data = yaml.safe_load(p.read_text()) or {}
    return {t["id"]: t for t in data.get("targets", []) if isinstance(t, dict) and "id" in t}


def errata_markdown(errata: Sequence[Mapping[str, Any]], results: list[dict], prefix: str = "chapters/",
                    calibration_targets: str | os.PathLike = CALIBRATION_TARGETS_FILE) -> str:
    """The errata page (MyST markdown).

    Parameters
    ----------
    errata : sequence of dict
        From :func:`load_errata`.
    results : list of dict
        The build's results (:func:`cfs_support.results.load_results`).
    prefix : str
        Path from the page to the chapter pages.
    calibration_targets : path-like
        ``data/calibration_targets.yaml``, for entries that name a target.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        If an entry names a claim id no notebook records, or an unknown
        calibration target.
    """
    known = _require(errata_claim_ids(errata), results, "data/errata.yaml")
    targets = _calibration_targets(calibration_targets)
    n_fail = sum(1 for e in errata if not _all_pass(e["claims"], known))
    lines = [
        "# Errata of the thesis",
        "",
        "The misprints and contradictions this edition found in the thesis, generated from "
        "`data/errata.yaml` and this build's results: for each, where it is, what is printed, why it "
        "is taken to be wrong, the **computed evidence** (the claims, with the values this build "
        "computed, each linked to the cell that computed it) and what the book uses instead.  "
        "Printed thesis numbers appear only in the claims' *thesis* column, as targets.",
        "",
        f"**{len(errata)} errata; the evidence of {len(errata) - n_fail} passes in this build"
        + (f", of {n_fail} does not (see the failing claims)." if n_fail else ".") + "**",
        "",
        "| erratum | where | evidence |",
        "|---|---|---|",
    ]
    for e in errata:
        ok = _all_pass(e["claims"], known)
        where = e["where"]
        loc = f"{where.get('section', '')}: {', '.join(where.get('items', []))}"
        lines.append(f"| [{_text(e['title'])}](#erratum-{e['id']}) | {loc} | "
                     f"{len(e['claims'])} claims, {'all pass' if ok else '**some fail**'} |")
    lines.append("")
    for e in errata:
        where = e["where"]
        lines += [f"(erratum-{e['id']})=", f"## {_text(e['title'])}", "",
                  f"**Where:** section {where.get('section', '')}; {', '.join(where.get('items', []))}.", "",
                  f"**Printed:** {_text(e['printed'])}", "",
                  f"**Finding:** {_text(e['finding'])}", "",
                  f"**The book uses:** {_text(e['book_uses'])}", "",
                  "**Computed evidence:**", ""]
        lines += _claim_table(e["claims"], known, prefix)
        lines.append("")
        for tid in e.get("calibration_targets", []) or []:
            if tid not in targets:
                raise ValueError(f"data/errata.yaml: erratum {e['id']!r} names unknown calibration target {tid!r}")
            t = targets[tid]
            lines += [f"Calibration target `{tid}` (`data/calibration_targets.yaml`): {_text(t.get('quantity', ''))}; "
                      f"thesis value {t.get('value')} {t.get('unit', '')} (a target)"
                      + (f"; {_text(t['note'])}" if t.get("note") else "") + ".", ""]
        if e.get("discussed"):
            lines += ["**Discussed in:** " + "; ".join(f"`{_text(d)}`" for d in e["discussed"]), ""]
    return "\n".join(lines) + "\n"


def conclusions_markdown(conclusions: Mapping[str, Any], results: list[dict], prefix: str = "chapters/") -> str:
    """The conclusions page (MyST markdown): Chapter 8 checked against this build.

    Parameters
    ----------
    conclusions : dict
        From :func:`load_conclusions`.
    results : list of dict
        The build's results.
    prefix : str
        Path from the page to the chapter pages.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        If a claim id named in the file is not recorded by any notebook.
    """
    known = _require(conclusions_claim_ids(conclusions), results, "data/conclusions.yaml")
    verdicts: list[tuple[str, str]] = []
    body: list[str] = []
    for s in conclusions["sections"]:
        body += [f"## {s['id']} {_text(s['title'])}", ""]
        for k, st in enumerate(s["statements"], 1):
            ids = list(st.get("claims", []))
            extra = list(st.get("extra_claims", []) or [])
            v = statement_verdict([c for _, _, c in _records(ids + extra, known)], extends=bool(st.get("extends")))
            verdicts.append((s["id"], v))
            failing = [(i, stem) for i, stem, c in _records(ids + extra, known) if not c["pass"]]
            body += [f"{k}. {_badge(v)} {_text(st['text'])}", ""]
            if failing:
                body += ["   Failing: " + ", ".join(claim_link_html(stem, i, prefix) for i, stem in failing) + ".", ""]
            if st.get("extends"):
                body += [f"   *Extended:* {_text(st['extends'])}", ""]
            if ids:
                body += ["   " + line for line in _claim_table(ids + extra, known, prefix)]
                body.append("")
    lines = [
        "# Conclusions (Chapter 8) checked",
        "",
        "The thesis's main results (8.1.1-8.1.4), statement by statement, each checked by the claims "
        "this build computed (generated from `data/conclusions.yaml` and the results; no verdict is "
        "typed).  A statement is **confirmed** when all its claims pass, **not reproduced** when any "
        "fails, and **extended** when all pass and the book measures something the thesis did not.  "
        "Each claim links to the cell that computed it; the [scorecard](scorecard) explains every "
        "failure.",
        "",
        "| section | statements | " + " | ".join(VERDICTS) + " |",
        "|---|---:|" + "---:|" * len(VERDICTS),
    ]
    for s in conclusions["sections"]:
        vs = [v for sid, v in verdicts if sid == s["id"]]
        lines.append(f"| {s['id']} {_text(s['title'])} | {len(vs)} | "
                     + " | ".join(str(vs.count(v)) for v in VERDICTS) + " |")
    lines += [f"| **all** | {len(verdicts)} | " + " | ".join(str([v for _, v in verdicts].count(v))
                                                          for v in VERDICTS) + " |", ""]
    lines += body
    lines += ["## 8.2 Directions for further work", "",
              "Each direction the thesis names, with what this edition did about it.", ""]
    for k, fw in enumerate(conclusions.get("further_work", []), 1):
        lines += [f"{k}. **{_text(fw['text'])}**", "", f"   *This edition:* {_text(fw['done'])}", ""]
        ids = list(fw.get("claims", []) or [])
        if ids:
            lines += ["   " + line for line in _claim_table(ids, known, prefix)]
            lines.append("")
    return "\n".join(lines) + "\n"
