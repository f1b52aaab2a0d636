"""Claims, results JSON and the scorecard.

Every chapter notebook records what it computed as *claims* and writes them to
``results/<stem>.json``::

    {"notebook": "05a_sdm_coupling", "profile": "quick",
     "claims": [{"id": "table_5_1.I.omega_1", "thesis": 0.5365,
                 "value": 0.53651..., "rel_diff": 2.4e-05, "tol": 1e-3,
                 "pass": true, "note": "..."}, ...]}

``thesis`` is the number printed in the thesis (``None`` where the thesis gives
none); it is a *target to compare against*, never an output.  ``value`` is what
the run computed.  A claim passes when

* ``thesis`` is given: ``rel_diff = |value - thesis| / |thesis| <= tol``;
* ``thesis`` is ``None`` and ``value`` is a number: ``value <= tol`` (the value
  is then an error measure, e.g. the largest difference between two methods);
* ``value`` is a bool: ``value == expected`` (default ``True``).

Where the printed thesis value is a typo (it disagrees with the physics it
describes, while its neighbours agree), the claim is marked
``thesis_typo=True`` and must carry a ``reference`` computed by an
independent method; it then passes when ``value`` agrees with that reference,
``rel_diff`` still shows the distance from the printed number, and the note
says why the printed number is taken to be wrong.

The scorecard page of the book (:func:`scorecard_markdown`) is generated from
all results files: a summary by chapter (claims, pass, fail), the failing
claims first with their notes, then one row per claim grouped by chapter.
Every claim id links to the notebook cell that computed it: when
:meth:`Results.claim` runs inside a Jupyter kernel it displays an invisible
anchor ``<span id="claim-...">`` (:func:`claim_anchor`) in that cell's output,
one output per cell however many claims the cell records.
"""
from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from .validation import as_comparison_pair

__all__ = ["Claim", "Results", "load_results", "scorecard_markdown", "max_rel_diff", "rel_norm_diff",
           "pole_distance", "thesis_values", "is_thesis_typo", "claim_anchor", "claim_href", "claim_link_html",
           "chapter_title", "claims_by_id", "chapter_summary", "format_value"]

_ID_RE = re.compile(r"^(table|fig|eq|sec|bench)_[0-9A-Za-z]+(_[0-9A-Za-z]+)*\.[A-Za-z0-9_.\-]+$")
_SIGNIFICANT = 10  # digits kept in results JSON, so runs are byte-identical


def _round(x):
    """Round a float to ``_SIGNIFICANT`` significant digits for stable JSON."""
    if x is None or isinstance(x, bool):
        return x
    x = float(x)
    if x == 0.0 or not math.isfinite(x):
        return x
    return float(f"{x:.{_SIGNIFICANT - 1}e}")


def _as_number(value, what):
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (str, bytes)):
        raise TypeError(f"claim {what} must be a real number or bool, got a string {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"claim {what} must be a real number or bool, got {type(value).__name__}") from exc
    if np.iscomplexobj(value):
        raise TypeError(f"claim {what} must be real, got a complex number")
    return v


@dataclass
class Claim:
    """One computed result compared with its target.

    Parameters
    ----------
    id : str
        ``table_<chapter>_<n>.<structure or row>.<quantity>_<index>`` or
        ``fig_<chapter>_<n>.<what>``.
    value : float or bool
        What this run computed.
    thesis : float, optional
        The value printed in the thesis (a target, labelled as such).
    tol : float, optional
        Relative tolerance against ``thesis``, or the bound on ``value`` when
        there is no thesis value.
    note : str
        Explains the claim or any disagreement (e.g. a thesis typo).
    expected : bool
        For bool claims, the value that passes.
    reference : float, optional
        The same quantity computed by an independent method.
    thesis_typo : bool
        The printed thesis value is judged a typo: pass/fail is decided
        against ``reference`` instead, and ``note`` must explain.
    """

    id: str
    value: float | bool
    thesis: float | None = None
    tol: float | None = None
    note: str = ""
    expected: bool = True
    reference: float | None = None
    thesis_typo: bool = False
    rel_diff: float | None = field(init=False, default=None)
    passed: bool = field(init=False, default=False)

    def __post_init__(self):
        if not isinstance(self.id, str) or not _ID_RE.match(self.id):
            raise ValueError(
                f"claim id {self.id!r} does not follow 'table_<ch>_<n>.<row>.<quantity>' "
                "or 'fig_<ch>_<n>.<what>'"
            )
        self.value = _as_number(self.value, f"{self.id!r} value")
        if isinstance(self.value, float) and not math.isfinite(self.value):
            raise ValueError(f"claim {self.id!r} value is NaN or inf: the computation failed")
        if self.thesis is not None:
            self.thesis = _as_number(self.thesis, f"{self.id!r} thesis value")
        if isinstance(self.value, bool):
            self.passed = self.value == bool(self.expected)
            return
        if self.tol is None:
            raise ValueError(f"claim {self.id!r} needs a tolerance 'tol' to decide pass/fail")
        if self.tol < 0:
            raise ValueError(f"claim {self.id!r} has a negative tolerance {self.tol}")
        if self.thesis_typo:
            if self.reference is None or self.thesis is None or not self.note:
                raise ValueError(
                    f"claim {self.id!r}: a thesis typo needs the printed value, an independently "
                    "computed 'reference' and a note saying why"
                )
        if self.reference is not None:
            self.reference = _as_number(self.reference, f"{self.id!r} reference")
        if self.thesis is not None:
            if self.thesis == 0:
                self.rel_diff = abs(self.value)
            else:
                self.rel_diff = abs(self.value - self.thesis) / abs(self.thesis)
            self.passed = self.rel_diff <= self.tol
            if self.thesis_typo:
                self.passed = abs(self.value - self.reference) <= self.tol * abs(self.reference)
        else:
            self.passed = self.value <= self.tol

    def as_dict(self) -> dict:
        """The claim as the JSON record of the results file."""
        return {
            "id": self.id,
            "thesis": _round(self.thesis),
            "value": _round(self.value),
            "rel_diff": _round(self.rel_diff),
            "tol": _round(self.tol),
            "pass": bool(self.passed),
            "note": self.note,
            **({"reference": _round(self.reference)} if self.reference is not None else {}),
            **({"thesis_typo": True} if self.thesis_typo else {}),
        }


class Results:
    """Collects the claims of one notebook run and writes ``results/<stem>.json``.

    Parameters
    ----------
    notebook : str
        The notebook stem, e.g. ``"05a_sdm_coupling"``.
    profile : str
        The papermill profile the notebook ran with (``"quick"`` or ``"full"``).
    """

    def __init__(self, notebook: str, profile: str) -> None:
        self.notebook = str(notebook)
        self.profile = str(profile)
        self.claims: list[Claim] = []

    def claim(self, id: str, value: object, thesis: object = None, tol: float | None = None, note: str = "",
              expected: bool = True, reference: object = None, thesis_typo: bool = False) -> Claim:
        """Record a claim (see :class:`Claim`) and return it.

        Raises
        ------
        ValueError
            If a claim with the same id was already recorded.
        """
        if any(c.id == id for c in self.claims):
            raise ValueError(f"claim {id!r} recorded twice")
        c = Claim(id=id, value=value, thesis=thesis, tol=tol, note=note, expected=expected,
                  reference=reference, thesis_typo=thesis_typo)
        self.claims.append(c)
        self._show_anchor(c.id)
        return c

    def _show_anchor(self, claim_id: str) -> None:
        """Display the claim's link target in the running cell (only inside a Jupyter kernel).

        All claims of one cell share one display output, updated in place, so
        a cell recording many claims gets one invisible line, not many.
        """
        try:
            from IPython import get_ipython
            from IPython.display import HTML, display, update_display
        except ImportError:  # pragma: no cover - IPython is a dependency of the book only
            return
        shell = get_ipython()
        if shell is None or not hasattr(shell, "kernel"):
            return
        cell = getattr(shell, "execution_count", None)
        state = getattr(self, "_anchor_state", None)
        if state is None or state["cell"] != cell:
            state = {"cell": cell, "ids": [], "display_id": f"claims-{self.notebook}-{cell}-{len(self.claims)}"}
            self._anchor_state = state
            state["ids"].append(claim_id)
            display(HTML(_anchor_html(state["ids"])), display_id=state["display_id"])
        else:
            state["ids"].append(claim_id)
            update_display(HTML(_anchor_html(state["ids"])), display_id=state["display_id"])

    def figure_caption(self, figure_id: str) -> None:
        """Show the caption of this notebook's figure ``figure_id`` under the figure just displayed.

        The caption (:func:`cfs_support.figures.show_figure_caption`) numbers
        the figure like the thesis's and quotes the thesis statement it checks,
        from ``data/figures.yaml``; its claim links point at this notebook's
        page.  Call it on the line after ``plt.show()``.  Records nothing: the
        results JSON is unchanged.

        Parameters
        ----------
        figure_id : str
            The figure's id in ``data/figures.yaml``.

        Raises
        ------
        ValueError
            No such figure, or a figure of another notebook.
        """
        from .figures import show_figure_caption

        show_figure_caption(figure_id, notebook=self.notebook)

    def as_dict(self) -> dict:
        """The results file's JSON record (notebook, profile, claims)."""
        return {
            "notebook": self.notebook,
            "profile": self.profile,
            "claims": [c.as_dict() for c in self.claims],
        }

    def table(self) -> list[dict]:
        """The claims as rows (list of dicts) for display in a notebook."""
        return [c.as_dict() for c in self.claims]

    def write(self, results_dir: str | Path) -> Path:
        """Write ``<results_dir>/<notebook>.json`` (deterministic) and return its path."""
        path = Path(results_dir) / f"{self.notebook}.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.as_dict(), indent=1, sort_keys=False) + "\n")
        return path


_ANCHOR_BAD = re.compile(r"[^A-Za-z0-9_-]")


def claim_anchor(claim_id: str) -> str:
    """The HTML id of a claim's link target: ``claim-`` + the id with ``.`` as ``-``.

    Only letters, digits, ``_`` and ``-`` remain, so the id is a valid HTML
    id and also a valid CSS identifier (a URL fragment that a page script may
    pass to ``querySelector`` never raises).

    Parameters
    ----------
    claim_id : str
        The claim's id, e.g. ``"table_5_1.I.omega_1"``.

    Returns
    -------
    str
        E.g. ``"claim-table_5_1-I-omega_1"``.
    """
    return "claim-" + _ANCHOR_BAD.sub("-", str(claim_id))


def _anchor_html(ids: list[str]) -> str:
    spans = "".join(f'<span class="claim-anchor" id="{claim_anchor(i)}"></span>' for i in ids)
    return f'<div class="claim-anchors" aria-hidden="true">{spans}</div>'


def claim_href(stem: str, claim_id: str, prefix: str = "chapters/") -> str:
    """Link from a book page to the cell of notebook ``stem`` that computed ``claim_id``.

    Parameters
    ----------
    stem : str
        The notebook stem.
    claim_id : str
        The claim's id.
    prefix : str
        Path from the linking page to the chapter pages (``"chapters/"`` from
        the book's top level).

    Returns
    -------
    str
        ``"<prefix><stem>.html#<claim_anchor(claim_id)>"``.
    """
    return f"{prefix}{stem}.html#{claim_anchor(claim_id)}"


def claim_link_html(stem: str, claim_id: str, prefix: str = "chapters/") -> str:
    """An inline HTML link ``<a class="claim-link" href=...><code>id</code></a>`` to a claim's cell.

    Raw HTML, so that MyST tables carry it without Sphinx resolving the
    target as a document (the chapter pages are built from notebooks).

    Parameters
    ----------
    stem, claim_id, prefix
        As :func:`claim_href`.

    Returns
    -------
    str
    """
    import html

    return (f'<a class="claim-link" href="{html.escape(claim_href(stem, claim_id, prefix))}">'
            f'<code>{html.escape(claim_id)}</code></a>')


def claims_by_id(results: list[dict]) -> dict[str, list[tuple[str, dict]]]:
    """Every claim of the loaded results by id: ``{id: [(stem, claim record), ...]}``.

    An id may be recorded by more than one notebook (e.g. the implemented
    controller's state count in Chapters 6 and 7): each record is kept, in
    notebook order.

    Parameters
    ----------
    results : list of dict
        As returned by :func:`load_results`.

    Returns
    -------
    dict

    Raises
    ------
    ValueError
        If one notebook records an id twice, or two of its ids map to one
        HTML anchor (:func:`claim_anchor`).
    """
    out: dict[str, list[tuple[str, dict]]] = {}
    for r in results:
        anchors: dict[str, str] = {}
        for c in r["claims"]:
            a = claim_anchor(c["id"])
            if a in anchors:
                what = "records" if anchors[a] == c["id"] else f"maps {anchors[a]!r} and"
                raise ValueError(f"notebook {r['notebook']} {what} {c['id']!r} to one HTML anchor {a!r}")
            anchors[a] = c["id"]
            out.setdefault(c["id"], []).append((r["notebook"], c))
    return out


def load_results(results_dir: str | Path) -> list[dict]:
    """Load every ``*.json`` results file in ``results_dir``, sorted by notebook."""
    out = []
    for p in sorted(Path(results_dir).glob("*.json")):
        data = json.loads(p.read_text())
        for key in ("notebook", "profile", "claims"):
            if key not in data:
                raise ValueError(f"results file {p} lacks the '{key}' field")
        out.append(data)
    return out


def format_value(x: float | bool | None) -> str:
    """A claim's number as the scorecard prints it (``--`` for none, ``yes``/``no`` for a bool).

    Parameters
    ----------
    x : float, bool or None

    Returns
    -------
    str
    """
    return _fmt(x)


def _fmt(x):
    if x is None:
        return "--"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if x == 0:
        return "0"
    if 1e-3 <= abs(x) < 1e5:
        return f"{x:.6g}"
    return f"{x:.2e}"


_CHAPTER_TITLES = {
    "03": "Chapter 3 - Identification",
    "04": "Chapter 4 - LFT modification",
    "05a": "Chapter 5.4 - SDM coupling",
    "05b": "Chapter 5.5-5.7 - Connection of Str2",
    "06": "Chapter 6 - Synthesis setup",
    "07": "Chapter 7 - Docked control",
    "A": "Appendix i - Full information",
    "02": "The testbed",
}


def chapter_title(stem: str) -> str:
    """The scorecard's title of notebook ``stem`` (the stem itself if unknown).

    Parameters
    ----------
    stem : str
        E.g. ``"05a_sdm_coupling"``.

    Returns
    -------
    str
    """
    return _CHAPTER_TITLES.get(stem.split("_", 1)[0], stem)


def chapter_summary(results: list[dict]) -> list[dict]:
    """Claims, passes and failures of each notebook, in the given order.

    Parameters
    ----------
    results : list of dict
        As returned by :func:`load_results`.

    Returns
    -------
    list of dict
        ``{"notebook", "title", "claims", "pass", "fail"}`` per notebook.
    """
    out = []
    for r in results:
        n = len(r["claims"])
        p = sum(bool(c["pass"]) for c in r["claims"])
        out.append({"notebook": r["notebook"], "title": chapter_title(r["notebook"]), "claims": n,
                    "pass": p, "fail": n - p})
    return out


def _cell(text: object) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _mark(c: dict) -> str:
    mark = "pass" if c["pass"] else "**FAIL**"
    if c.get("thesis_typo"):
        mark += " (thesis typo)"
    return mark


def scorecard_markdown(results: list[dict]) -> str:
    """The scorecard page (MyST markdown) from loaded results files.

    A summary by chapter (claims, pass, fail), the failing claims with their
    notes, then every claim grouped by chapter.  Every claim id links to the
    cell of its chapter page that computed it (:func:`claim_href`).

    Parameters
    ----------
    results : list of dict
        As returned by :func:`load_results`.

    Returns
    -------
    str
    """
    lines = [
        "# Scorecard",
        "",
        "Every row below was computed by the chapter notebooks in this build; "
        "nothing here is typed in.  **Thesis** is the value printed in the 1992 "
        "thesis (a target, `--` where the thesis gives none), **computed** is this "
        "run's value, **rel. diff** is |computed - thesis| / |thesis| and **tol** the "
        "tolerance that decides pass/fail.  Where there is no thesis value, the "
        "computed value is an error measure (or a yes/no property) checked against "
        "the tolerance.  Each claim id links to the notebook cell that computed it.",
        "",
    ]
    n_all = sum(len(r["claims"]) for r in results)
    n_pass = sum(bool(c["pass"]) for r in results for c in r["claims"])
    lines += [f"**{n_pass} of {n_all} claims pass.**", "", "## Summary by chapter", "",
              "| chapter | notebook | claims | pass | fail |", "|---|---|---:|---:|---:|"]
    for row in chapter_summary(results):
        fail = f"**{row['fail']}**" if row["fail"] else "0"
        lines.append(f"| {row['title']} | `{row['notebook']}` | {row['claims']} | {row['pass']} | {fail} |")
    lines += [f"| **all** | | {n_all} | {n_pass} | {n_all - n_pass} |", ""]
    failing = [(r["notebook"], c) for r in results for c in r["claims"] if not c["pass"]]
    lines += ["## Failing claims", ""]
    if failing:
        lines += ["Each failing claim with the explanation its notebook records.", "",
                  "| claim | chapter | thesis | computed | rel. diff | tol | note |",
                  "|---|---|---|---|---|---|---|"]
        for stem, c in failing:
            lines.append(
                f"| {claim_link_html(stem, c['id'])} | {chapter_title(stem)} | {_fmt(c['thesis'])} | "
                f"{_fmt(c['value'])} | {_fmt(c['rel_diff'])} | {_fmt(c['tol'])} | {_cell(c.get('note', ''))} |"
            )
    else:
        lines.append("None: every claim passes.")
    lines.append("")
    lines += ["## Every claim, by chapter", ""]
    for r in results:
        stem = r["notebook"]
        lines += [f"### {chapter_title(stem)}", "", f"Notebook `{stem}`, profile `{r['profile']}`.", ""]
        lines += ["| claim | thesis | computed | rel. diff | tol | pass | note |",
                  "|---|---|---|---|---|---|---|"]
        for c in r["claims"]:
            lines.append(
                f"| {claim_link_html(stem, c['id'])} | {_fmt(c['thesis'])} | {_fmt(c['value'])} | "
                f"{_fmt(c['rel_diff'])} | {_fmt(c['tol'])} | {_mark(c)} | {_cell(c.get('note', ''))} |"
            )
        lines.append("")
    return "\n".join(lines) + "\n"


def max_rel_diff(a: npt.ArrayLike, b: npt.ArrayLike) -> float:
    """Largest difference between two arrays, relative to the largest ``|b|``.

    The comparison measure of the scorecard's "equal to machine precision"
    claims: ``max |a - b| / max |b|`` over all entries (e.g. all frequencies
    and channels of two FRD arrays).

    Raises
    ------
    ValueError
        If the shapes differ, or ``b`` is identically zero.
    """
    a, b = as_comparison_pair(a, b)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def rel_norm_diff(a: npt.ArrayLike, b: npt.ArrayLike) -> float:
    """Relative difference of two arrays in the 2-norm, ``||a - b|| / ||b||``.

    The comparison measure of Appendix i's "equal to machine precision"
    claims on matrices (e.g. ``X_inf`` of Fig. i.1 against the ``X_inf`` of
    [DGK] or of an independent Riccati solver): the Frobenius norm for
    matrices (:func:`numpy.linalg.norm` of the flattened entries otherwise),
    so that one badly wrong entry and many slightly wrong ones are both seen.

    Parameters
    ----------
    a, b : array_like
        Same shape; ``b`` is the reference.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        If the shapes differ, or ``b`` is identically zero.
    """
    a, b = as_comparison_pair(a, b)
    scale = np.linalg.norm(b)
    return float(np.linalg.norm(a - b) / scale)


def pole_distance(p: npt.ArrayLike, q: npt.ArrayLike) -> float:
    """Largest relative distance between two sets of poles, optimally paired.

    The poles are paired by a minimum-cost assignment
    (:func:`scipy.optimize.linear_sum_assignment`) so that closely spaced
    poles are not mismatched by sorting; the result is
    ``max_k |p_k - q_k| / |q_k|`` (absolute distance for a pole at 0).

    Raises
    ------
    ValueError
        If the two sets have different sizes.
    """
    from scipy.optimize import linear_sum_assignment

    p = np.ravel(np.asarray(p, dtype=complex))
    q = np.ravel(np.asarray(q, dtype=complex))
    if p.shape != q.shape:
        raise ValueError(f"pole sets differ in size: {p.size} and {q.size}")
    if p.size == 0:
        return 0.0
    cost = np.abs(p[:, None] - q[None, :])
    i, j = linear_sum_assignment(cost)
    scale = np.where(np.abs(q[j]) > 0, np.abs(q[j]), 1.0)
    return float(np.max(cost[i, j] / scale))


THESIS_VALUES_FILE = Path(__file__).resolve().parent.parent / "data" / "thesis_values.yaml"


def thesis_values(table: str, path: str | Path = THESIS_VALUES_FILE) -> dict:
    """Values printed in the thesis for ``table`` (targets, never outputs).

    They live in ``data/thesis_values.yaml``, labelled by table, so that no
    notebook types a thesis number into its code.

    Raises
    ------
    KeyError
        If the file has no entry for ``table``.
    """
    import yaml

    data = yaml.safe_load(Path(path).read_text())
    if table not in data:
        raise KeyError(f"data/thesis_values.yaml has no entry {table!r}; it has {sorted(data)}")
    return data[table]


def is_thesis_typo(printed: float, computed: float, reference: float, tol: float,
                   reference_tol: float = 1e-6) -> bool:
    """Is a printed thesis value a typo: far from the computation, which an independent method confirms?

    The judgement behind ``thesis_typo=True`` claims (Table 5.2): the
    printed value misses the computed one by more than ``tol`` (relative),
    while the computed value agrees with an independent ``reference`` (e.g.
    the undamped eigenvalues of ``K v = omega^2 M v``) to ``reference_tol``.
    If the computation were wrong the reference would disagree too.

    Parameters
    ----------
    printed : float
        The number in the thesis (nonzero).
    computed : float
        The value computed here.
    reference : float
        The same quantity by an independent method (nonzero).
    tol : float
        Relative agreement expected with a correct printed value (e.g. its
        printed precision).
    reference_tol : float
        Relative agreement required between ``computed`` and ``reference``.

    Returns
    -------
    bool

    Raises
    ------
    ValueError
        A zero ``printed`` or ``reference``.
    """
    if printed == 0 or reference == 0:
        raise ValueError("printed and reference values must be nonzero for a relative comparison")
    return bool(abs(printed - computed) / printed > tol and abs(computed - reference) / reference < reference_tol)
