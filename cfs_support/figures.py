"""The book's figures, numbered like the thesis's, each captioned with the thesis statement it checks.

Every figure a chapter notebook draws has one entry in ``data/figures.yaml``
(:data:`FIGURES_FILE`): a stable id, the book's figure number (the thesis's
number where the book redraws a thesis figure, e.g. ``"7.11"`` or
``"3.3–3.6"``; ``"<chapter>.B<k>"`` for a figure beyond the thesis), the thesis
figures it corresponds to, the thesis's statement it checks quoted verbatim
(the figure's caption and/or the sentence of the text that makes the claim),
where that statement is (section, page), one line on what the figure shows
here, and the ids of the notebook's claims that check the statement.

The notebook shows the caption on the line right after the figure is
displayed, with :meth:`cfs_support.results.Results.figure_caption` (which
calls :func:`show_figure_caption` with the notebook's stem)::

    plt.show()
    res.figure_caption("voice_coil_rms")

It renders as (:func:`figure_caption_html`)

    **Figure 7.1** (thesis Fig. 7.1) — <what it shows>. *Thesis:* “<quote>”
    (§7.2.3, p. 145). Checked by: <links to the claims' cells>

as one ``<div class="figure-caption" id="figure-<id>">`` under the figure (so
a page can link to ``#figure-<id>``).  Claim links are
:func:`cfs_support.results.claim_link_html` relative to the chapter page.

Adding a figure to a notebook (how the lead captions new figures):

1. add an entry to ``data/figures.yaml`` (unique ``id`` and ``number``, the
   ``notebook`` stem, the ``quote`` copied verbatim from the thesis text, the
   ``claims`` it relates to, which must be claims of that notebook);
2. put ``res.figure_caption("<id>")`` on the line after the ``plt.show()``
   (or after the ``display(HTML(mode_animation_html(...)))``);
3. ``tests/test_figures.py`` then checks the quote is in the thesis, every
   figure display is followed by a caption call with an existing id, the
   numbers are unique and the claim ids exist in the notebook's source; the
   browser check of ``tests/test_book.py`` checks every figure on every
   chapter page has a caption whose claim links resolve.

Why not Jupyter Book's own figure numbering: MyST ``{glue:figure}`` with a
``:name:`` numbers figures through Sphinx's ``numfig``, sequentially per
document (1, 2, 3, ... or 7.1, 7.2, ... by toctree section).  It cannot give
the thesis's numbers (the book redraws Figs. 7.1-7.6, 7.10 and 7.11-7.13 in
one chapter, some thesis figures together as one, and adds figures the
thesis lacks), and it needs each figure moved out of its code cell into a
``glue`` call plus a Markdown cell -- a restructuring of every figure cell.
The captions here are plain cell outputs instead, numbered from the data file.
"""
from __future__ import annotations

import functools
import html
import re
from dataclasses import dataclass
from pathlib import Path

__all__ = ["FIGURES_FILE", "Figure", "load_figures", "figure_caption_html", "figure_caption_markdown",
           "show_figure_caption", "figure_anchor", "normalise_thesis_text", "quote_in_text"]

#: The data file of the book's figures.
FIGURES_FILE = Path(__file__).resolve().parent.parent / "data" / "figures.yaml"

_NUMBER_RE = re.compile(r"^(?:\d+|i)\.(?:\d+|B\d+)(?:[–/](?:(?:\d+|i)\.)?\d+)?$")
_FIELDS = ("id", "notebook", "number", "thesis", "quote", "section", "page", "shows", "claims")


@dataclass(frozen=True)
class Figure:
    """One figure of the book (an entry of ``data/figures.yaml``).

    Attributes
    ----------
    id : str
        Stable id, e.g. ``"voice_coil_rms"``.
    notebook : str
        Stem of the chapter notebook that draws it.
    number : str
        The book's number: the thesis's (``"7.1"``, ``"3.3–3.6"``) or
        ``"<chapter>.B<k>"`` beyond the thesis.
    thesis : tuple of str
        Thesis figures it corresponds to (empty beyond the thesis).
    quote : tuple of str
        The thesis's statement it checks, each passage verbatim.
    section : str
        Thesis section(s) of the quoted statement.
    page : int
        Thesis page of the figure (or of the section).
    shows : str
        One line: what the figure shows here.
    claims : tuple of str
        Ids of the notebook's claims that check the statement.
    """

    id: str
    notebook: str
    number: str
    thesis: tuple[str, ...]
    quote: tuple[str, ...]
    section: str
    page: int
    shows: str
    claims: tuple[str, ...]

    @property
    def beyond_thesis(self) -> bool:
        """True for a figure numbered ``<chapter>.B<k>`` (no thesis figure of that number)."""
        return ".B" in self.number


def _entry(raw: object, k: int) -> Figure:
    if not isinstance(raw, dict):
        raise ValueError(f"figures entry {k} is not a mapping")
    missing = [f for f in _FIELDS if f not in raw]
    extra = sorted(set(raw) - set(_FIELDS))
    if missing or extra:
        raise ValueError(f"figures entry {k} ({raw.get('id')!r}): missing {missing}, unknown {extra}")
    quote = raw["quote"]
    quote = (quote,) if isinstance(quote, str) else tuple(quote)
    fig = Figure(id=str(raw["id"]), notebook=str(raw["notebook"]), number=str(raw["number"]),
                 thesis=tuple(str(t) for t in raw["thesis"]), quote=tuple(str(q) for q in quote),
                 section=str(raw["section"]), page=raw["page"], shows=str(raw["shows"]).strip(),
                 claims=tuple(str(c) for c in raw["claims"]))
    if not re.fullmatch(r"[a-z][a-z0-9_]*", fig.id):
        raise ValueError(f"figure id {fig.id!r} must be lower-case letters, digits and _")
    if not _NUMBER_RE.match(fig.number):
        raise ValueError(f"figure {fig.id!r}: number {fig.number!r} is not like '7.11', '3.3–3.6' or '7.B1'")
    if not isinstance(fig.page, int) or isinstance(fig.page, bool) or fig.page < 1:
        raise ValueError(f"figure {fig.id!r}: page must be a positive integer, got {fig.page!r}")
    if not fig.quote or not all(q.strip() for q in fig.quote):
        raise ValueError(f"figure {fig.id!r}: no quote")
    if not fig.claims:
        raise ValueError(f"figure {fig.id!r}: no claims")
    if not fig.beyond_thesis and not fig.thesis:
        raise ValueError(f"figure {fig.id!r}: number {fig.number} without a thesis figure (use '<ch>.B<k>')")
    return fig


def load_figures(path: str | Path = FIGURES_FILE) -> dict[str, Figure]:
    """The book's figures by id, in book order.

    Parameters
    ----------
    path : path-like
        The data file (default :data:`FIGURES_FILE`).

    Returns
    -------
    dict
        ``{id: Figure}``.

    Raises
    ------
    ValueError
        A malformed entry, or two figures sharing an id or a number.

    Notes
    -----
    The parse of the file's text is kept (keyed by the text itself): a
    notebook captions a dozen figures, one call each.
    """
    return dict(_parsed_figures(str(path), Path(path).read_text(encoding="utf-8")))


@functools.lru_cache(maxsize=4)
def _parsed_figures(path: str, text: str) -> dict[str, Figure]:
    """:func:`load_figures` of one text of the file (``path`` for the messages)."""
    import yaml

    data = yaml.safe_load(text)
    if not isinstance(data, dict) or not isinstance(data.get("figures"), list):
        raise ValueError(f"{path}: expected a mapping with a 'figures' list")
    out: dict[str, Figure] = {}
    numbers: dict[str, str] = {}
    for k, raw in enumerate(data["figures"]):
        fig = _entry(raw, k)
        if fig.id in out:
            raise ValueError(f"figure id {fig.id!r} appears twice")
        if fig.number in numbers:
            raise ValueError(f"figures {numbers[fig.number]!r} and {fig.id!r} share the number {fig.number}")
        out[fig.id] = fig
        numbers[fig.number] = fig.id
    return out


def figure_anchor(figure_id: str) -> str:
    """The HTML id of a figure's caption: ``"figure-<id>"`` with ``_`` kept.

    Parameters
    ----------
    figure_id : str

    Returns
    -------
    str
    """
    return "figure-" + re.sub(r"[^A-Za-z0-9_-]", "-", str(figure_id))


def _get(figure_id: str, notebook: str | None, path: str | Path) -> Figure:
    figures = load_figures(path)
    if figure_id not in figures:
        raise ValueError(f"no figure {figure_id!r} in {path}; add an entry (see cfs_support.figures)")
    fig = figures[figure_id]
    if notebook is not None and fig.notebook != notebook:
        raise ValueError(f"figure {figure_id!r} belongs to notebook {fig.notebook!r}, not {notebook!r}")
    return fig


def _thesis_ref(fig: Figure) -> str:
    if not fig.thesis:
        return "beyond the thesis"
    figs = ", ".join(fig.thesis)
    word = "Figs." if len(fig.thesis) > 1 else "Fig."
    return f"thesis {word} {figs}" if not fig.beyond_thesis else f"cf. thesis {word} {figs}; beyond the thesis"


def _location(fig: Figure) -> str:
    return f"§{fig.section}, p. {fig.page}"


def figure_caption_markdown(figure_id: str, notebook: str | None = None, path: str | Path = FIGURES_FILE) -> str:
    """The caption as Markdown (claim links as inline HTML, which MyST passes through).

    ``**Figure 7.11–7.13** (thesis Figs. 7.11, 7.12, 7.13) — <shows>. *Thesis:*
    “<quote>” … “<quote>” (§7.3.2, p. 156). Checked by: <claim links>``

    Parameters
    ----------
    figure_id : str
        The figure's id in ``data/figures.yaml``.
    notebook : str, optional
        The notebook showing it; when given, the figure must belong to it.
    path : path-like
        The data file.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        Unknown id, or a figure of another notebook.
    """
    from .results import claim_link_html

    fig = _get(figure_id, notebook, path)
    quotes = " … ".join(f"“{q.strip()}”" for q in fig.quote)
    links = ", ".join(claim_link_html(fig.notebook, c, prefix="") for c in fig.claims)
    return (f"**Figure {fig.number}** ({_thesis_ref(fig)}) — {fig.shows}. "
            f"*Thesis:* {quotes} ({_location(fig)}). Checked by: {links}")


def figure_caption_html(figure_id: str, notebook: str | None = None, path: str | Path = FIGURES_FILE) -> str:
    """The caption as one HTML block ``<div class="figure-caption" id="figure-<id>">``.

    The same text as :func:`figure_caption_markdown`, escaped; claim links
    are :func:`cfs_support.results.claim_link_html` relative to the chapter
    page (``<stem>.html#claim-...``).

    Parameters
    ----------
    figure_id, notebook, path
        As :func:`figure_caption_markdown`.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        Unknown id, or a figure of another notebook.
    """
    from .results import claim_link_html

    fig = _get(figure_id, notebook, path)
    e = html.escape
    quotes = " … ".join(f"“{e(q.strip())}”" for q in fig.quote)
    links = ", ".join(claim_link_html(fig.notebook, c, prefix="") for c in fig.claims)
    return (f'<div class="figure-caption" id="{figure_anchor(fig.id)}" data-figure-number="{e(fig.number)}">'
            f"<p><strong>Figure {e(fig.number)}</strong> ({e(_thesis_ref(fig))}) — {e(fig.shows)}. "
            f"<em>Thesis:</em> {quotes} ({e(_location(fig))}). Checked by: {links}</p></div>")


def show_figure_caption(figure_id: str, notebook: str | None = None, path: str | Path = FIGURES_FILE) -> None:
    """Display :func:`figure_caption_html` in the running notebook cell, under the figure just shown.

    Call it on the line after the figure's ``plt.show()`` (notebooks use
    :meth:`cfs_support.results.Results.figure_caption`, which passes the
    notebook's stem).

    Parameters
    ----------
    figure_id, notebook, path
        As :func:`figure_caption_markdown`.

    Raises
    ------
    ValueError
        Unknown id, or a figure of another notebook.
    """
    from IPython.display import HTML, display

    display(HTML(figure_caption_html(figure_id, notebook, path)))


def normalise_thesis_text(text: str) -> str:
    """Whitespace and hyphenation normalised, for finding a quote in the thesis text.

    A hyphen followed by whitespace (a word broken at a line end) is removed
    together with the whitespace; then every run of whitespace becomes one
    space.  Nothing else changes: letters, punctuation, symbols and the
    transcription's TeX stay as printed.

    Parameters
    ----------
    text : str

    Returns
    -------
    str
    """
    text = re.sub(r"(?<=\w)-\s+(?=\w)", "", str(text))
    return re.sub(r"\s+", " ", text).strip()


def quote_in_text(quote: str, text: str) -> bool:
    """Whether ``quote`` occurs verbatim in ``text`` up to :func:`normalise_thesis_text`.

    Parameters
    ----------
    quote, text : str

    Returns
    -------
    bool
    """
    q = normalise_thesis_text(quote)
    return bool(q) and q in (_normalised_text(text) if isinstance(text, str) else normalise_thesis_text(text))


@functools.lru_cache(maxsize=4)
def _normalised_text(text: str) -> str:
    """:func:`normalise_thesis_text` of a text searched for many quotes (the thesis: 340 kB), computed once."""
    return normalise_thesis_text(text)
