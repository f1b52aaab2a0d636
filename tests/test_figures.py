"""The book's figures (:mod:`cfs_support.figures`, ``data/figures.yaml``).

* Every quoted thesis statement occurs verbatim in the thesis text, up to
  whitespace and line-end hyphenation (:func:`normalise_thesis_text`: a hyphen
  followed by whitespace is dropped with the whitespace, then every whitespace
  run is one space; nothing else is changed).  The text is
  ``$CFS_THESIS_TEXT`` (default: the project's shared transcription); the test
  is skipped, saying so, where neither exists.
* Every figure a notebook source displays (``plt.show()`` or
  ``display(HTML(mode_animation_html(...)))``) is followed by the statement
  ``res.figure_caption("<id>")`` with an id of that notebook's figures, and
  every figure of the data file is captioned exactly once, in book order.
* No two figures share an id or a number.
* Every claim a caption links is one the notebook's source records: a string
  literal of the source that is a claim id, or an f-string claim id of a
  ``res.claim(...)`` call with each formatted field standing for one
  dot-free id segment part.
* The caption renders with its number, the thesis reference, the escaped
  quote and links to the claims' anchors on the chapter page.
"""
from __future__ import annotations

import ast
import functools
import os
import re
from pathlib import Path

import pytest

from cfs_support import figures
from cfs_support.results import claim_href

ROOT = Path(__file__).resolve().parent.parent
SRC = ROOT / "notebooks" / "src"
THESIS_TEXT = Path(os.environ.get("CFS_THESIS_TEXT", "/work/shared/thesis/000_adf70469ae6c342d.txt"))
CLAIM_ID = re.compile(r"^(table|fig|eq|sec|bench)_[0-9A-Za-z]+(_[0-9A-Za-z]+)*\.[A-Za-z0-9_.\-]+$")

FIGS = figures.load_figures()


def _is_figure_display(node: ast.AST) -> bool:
    if not (isinstance(node, ast.Expr) and isinstance(node.value, ast.Call)):
        return False
    src = ast.unparse(node.value)
    return src == "plt.show()" or src.startswith("display(HTML(mode_animation_html(")


def _caption_id(node: ast.AST | None) -> str | None:
    """The id of a ``res.figure_caption("<id>")`` statement, else None."""
    if not (isinstance(node, ast.Expr) and isinstance(node.value, ast.Call)):
        return None
    f, args = node.value.func, node.value.args
    if (isinstance(f, ast.Attribute) and f.attr == "figure_caption" and isinstance(f.value, ast.Name)
            and f.value.id == "res" and len(args) == 1 and isinstance(args[0], ast.Constant)
            and isinstance(args[0].value, str)):
        return args[0].value
    return None


def figure_captions(source: str) -> list[tuple[int, str | None]]:
    """``[(line, caption id or None), ...]`` for every figure display of a notebook source, in order."""
    tree = ast.parse(source)
    out = []
    for body in [n.body for n in ast.walk(tree) if hasattr(n, "body") and isinstance(n.body, list)]:
        for k, node in enumerate(body):
            if _is_figure_display(node):
                out.append((node.lineno, _caption_id(body[k + 1] if k + 1 < len(body) else None)))
    return sorted(out)


def source_claim_patterns(source: str) -> tuple[set[str], list[re.Pattern]]:
    """Claim ids a notebook source can record: literal ids, and f-string templates of ``res.claim``."""
    tree = ast.parse(source)
    in_fstring = {id(v) for n in ast.walk(tree) if isinstance(n, ast.JoinedStr) for v in n.values}
    literals = {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)
                and id(n) not in in_fstring and CLAIM_ID.match(n.value)}
    templates = []
    for n in ast.walk(tree):
        if (isinstance(n, ast.Call) and isinstance(n.func, ast.Attribute) and n.func.attr == "claim"
                and n.args and isinstance(n.args[0], ast.JoinedStr)):
            parts = [re.escape(v.value) if isinstance(v, ast.Constant) else r"[^.]+" for v in n.args[0].values]
            templates.append(re.compile("^" + "".join(parts) + "$"))
    return literals, templates


def _notebooks() -> list[str]:
    return sorted(p.stem for p in SRC.glob("*.py"))


# ---------------------------------------------------------------------------
# the data file
# ---------------------------------------------------------------------------
@pytest.mark.skipif(not THESIS_TEXT.is_file(), reason=f"thesis text not found at {THESIS_TEXT} (set CFS_THESIS_TEXT)")
@pytest.mark.parametrize("fid", list(FIGS))
def test_quote_is_verbatim_in_the_thesis(fid):
    text = THESIS_TEXT.read_text(encoding="utf-8")
    for q in FIGS[fid].quote:
        assert figures.quote_in_text(q, text), f"figure {fid}: not in the thesis text: {q!r}"


def test_quote_check_can_fail():
    text = "The modal peak reduc-\n tion is of at least 10:1 (open loop:closed loop)   for the first few modes."
    assert figures.quote_in_text("The modal peak reduction is of at least 10:1 (open loop:closed loop) for", text)
    assert not figures.quote_in_text("The modal peak reduction is of at least 20:1", text)
    assert not figures.quote_in_text("the modal peak reduction", text)   # case is not normalised
    assert not figures.quote_in_text("   ", text)


def test_numbers_and_ids_unique_and_well_formed():
    numbers = [f.number for f in FIGS.values()]
    assert len(set(numbers)) == len(numbers)
    for f in FIGS.values():
        assert f.notebook in _notebooks(), f"figure {f.id}: no notebook {f.notebook!r}"
        if f.beyond_thesis:
            assert f.number.split(".")[0] in {"2", "3", "4", "5", "6", "7", "8", "i"}
        else:
            # a redrawn thesis figure carries the thesis's number: its first and last thesis figure
            first, last = f.number.replace("/", "–").split("–")[0], f.number.replace("/", "–").split("–")[-1]
            assert f.thesis[0] == first and last in (f.thesis[-1], f.thesis[-1].split(".")[-1]), f.id


def _write(tmp_path, entries):
    import yaml

    p = tmp_path / "figures.yaml"
    p.write_text(yaml.safe_dump({"figures": entries}, allow_unicode=True), encoding="utf-8")
    return p


def _entry(**kw):
    e = {"id": "a_fig", "notebook": "04_lft_modification", "number": "4.5", "thesis": ["4.5"],
         "quote": ["These can be cascaded with any number of SDM systems."], "section": "4.3", "page": 72,
         "shows": "a chain", "claims": ["fig_4_5.series_lft.frf_max_rel_err"]}
    e.update(kw)
    return e


def test_load_figures_rejects_duplicates_and_malformed_entries(tmp_path):
    with pytest.raises(ValueError, match="share the number 4.5"):
        figures.load_figures(_write(tmp_path, [_entry(), _entry(id="b_fig")]))
    with pytest.raises(ValueError, match="appears twice"):
        figures.load_figures(_write(tmp_path, [_entry(), _entry(number="4.6")]))
    with pytest.raises(ValueError, match="number '4-5'"):
        figures.load_figures(_write(tmp_path, [_entry(number="4-5")]))
    with pytest.raises(ValueError, match="missing \\['claims'\\]"):
        e = _entry()
        del e["claims"]
        figures.load_figures(_write(tmp_path, [e]))
    with pytest.raises(ValueError, match="without a thesis figure"):
        figures.load_figures(_write(tmp_path, [_entry(thesis=[])]))
    with pytest.raises(ValueError, match="page"):
        figures.load_figures(_write(tmp_path, [_entry(page="72")]))
    assert list(figures.load_figures(_write(tmp_path, [_entry(), _entry(id="b", number="4.B1", thesis=[])])))


# ---------------------------------------------------------------------------
# the notebooks
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("stem", _notebooks())
def test_every_figure_is_captioned_in_book_order(stem):
    caps = figure_captions((SRC / f"{stem}.py").read_text(encoding="utf-8"))
    missing = [line for line, cid in caps if cid is None]
    assert not missing, (f"{stem}: figure displayed at line(s) {missing} without res.figure_caption(\"<id>\") "
                         "on the next line (add an entry to data/figures.yaml, see cfs_support.figures)")
    unknown = [cid for _, cid in caps if cid not in FIGS or FIGS[cid].notebook != stem]
    assert not unknown, f"{stem}: captions of figures not in data/figures.yaml for this notebook: {unknown}"
    expected = [f.id for f in FIGS.values() if f.notebook == stem]
    assert [cid for _, cid in caps] == expected, f"{stem}: captions differ from data/figures.yaml (order/count)"


def test_the_caption_check_sees_a_missing_caption():
    src = ("import matplotlib.pyplot as plt\nplt.plot([1])\nplt.show()\nres.figure_caption(\"x\")\n"
           "for k in range(2):\n    plt.show()\nplt.show()\nprint(1)\n")
    assert figure_captions(src) == [(3, "x"), (6, None), (7, None)]


@functools.cache
def _notebook_claim_patterns(stem: str) -> tuple[set[str], list[re.Pattern]]:
    """source_claim_patterns of one notebook source, parsed once for all of its figures (only read)."""
    return source_claim_patterns((SRC / f"{stem}.py").read_text(encoding="utf-8"))


@pytest.mark.parametrize("fid", list(FIGS))
def test_caption_claims_are_recorded_by_the_notebook(fid):
    f = FIGS[fid]
    literals, templates = _notebook_claim_patterns(f.notebook)
    unknown = [c for c in f.claims if c not in literals and not any(t.match(c) for t in templates)]
    assert not unknown, f"figure {fid}: claims not recorded by {f.notebook}: {unknown}"


def test_claim_extraction_can_fail():
    literals, templates = source_claim_patterns(
        'res.claim("fig_4_5.a.b", 1)\nfor m in range(2):\n    res.claim(f"fig_7_1.peak.mode_{m + 1}", 1)\n')
    assert literals == {"fig_4_5.a.b"}
    assert any(t.match("fig_7_1.peak.mode_3") for t in templates)
    assert not any(t.match("fig_7_1.peak.mode_3.x") or t.match("fig_7_1.peak.other") for t in templates)


# ---------------------------------------------------------------------------
# the caption
# ---------------------------------------------------------------------------
def test_caption_html_and_markdown():
    f = FIGS["docking_controllers"]
    h = figures.figure_caption_html(f.id, notebook="07_docked_control")
    assert h.startswith(f'<div class="figure-caption" id="{figures.figure_anchor(f.id)}"')
    assert "<strong>Figure 7.11–7.13</strong> (thesis Figs. 7.11, 7.12, 7.13)" in h
    assert "(§7.3.2, p. 156)" in h
    for c in f.claims:
        assert f'href="{claim_href("07_docked_control", c, prefix="")}"' in h
    md = figures.figure_caption_markdown(f.id)
    assert md.startswith("**Figure 7.11–7.13** (thesis Figs. 7.11, 7.12, 7.13) — ")
    assert "*Thesis:* “On the left" in md and "” … “" in md
    beyond = figures.figure_caption_markdown("docking_block_structures")
    assert beyond.startswith("**Figure 7.B3** (beyond the thesis)")
    cf = figures.figure_caption_markdown("synthesis_closed_loop")
    assert cf.startswith("**Figure 7.B2** (cf. thesis Fig. 7.1; beyond the thesis)")


def test_caption_escapes_the_quote(tmp_path):
    p = _write(tmp_path, [_entry(quote=["a < b & c"], shows="x <y>")])
    h = figures.figure_caption_html("a_fig", path=p)
    assert "“a &lt; b &amp; c”" in h and "x &lt;y&gt;" in h


def test_caption_refuses_unknown_or_foreign_figures():
    with pytest.raises(ValueError, match="no figure 'nope'"):
        figures.figure_caption_html("nope")
    with pytest.raises(ValueError, match="belongs to notebook '07_docked_control', not '03_identification'"):
        figures.figure_caption_html("voice_coil_rms", notebook="03_identification")


def test_load_figures_follows_the_file_it_reads(tmp_path):
    """The parse is kept per text of the file: a rewritten file (even of the same size) is read anew."""
    p = _write(tmp_path, [_entry(id="a_fig")])
    first = figures.load_figures(p)
    assert list(first) == ["a_fig"] and figures.load_figures(p) == first
    first.clear()                                        # the caller's dict is its own
    assert list(figures.load_figures(p)) == ["a_fig"]
    _write(tmp_path, [_entry(id="b_fig")])
    assert list(figures.load_figures(p)) == ["b_fig"]
