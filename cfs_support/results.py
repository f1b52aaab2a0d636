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
all results files: one row per claim, grouped by chapter.
"""
from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

__all__ = ["Claim", "Results", "load_results", "scorecard_markdown", "max_rel_diff", "pole_distance",
           "thesis_values"]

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
        return c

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
}


def scorecard_markdown(results: list[dict]) -> str:
    """The scorecard page (MyST markdown) from loaded results files.

    Parameters
    ----------
    results : list of dict
        As returned by :func:`load_results`.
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
        "the tolerance.",
        "",
    ]
    n_all = sum(len(r["claims"]) for r in results)
    n_pass = sum(c["pass"] for r in results for c in r["claims"])
    lines += [f"**{n_pass} of {n_all} claims pass.**", ""]
    for r in results:
        stem = r["notebook"]
        key = stem.split("_", 1)[0]
        title = _CHAPTER_TITLES.get(key, stem)
        lines += [f"## {title}", "", f"Notebook `{stem}`, profile `{r['profile']}`.", ""]
        lines += ["| claim | thesis | computed | rel. diff | tol | pass | note |",
                  "|---|---|---|---|---|---|---|"]
        for c in r["claims"]:
            note = str(c.get("note", "")).replace("|", "\\|").replace("\n", " ")
            mark = "pass" if c["pass"] else "**FAIL**"
            if c.get("thesis_typo"):
                mark += " (thesis typo)"
            lines.append(
                f"| `{c['id']}` | {_fmt(c['thesis'])} | {_fmt(c['value'])} | "
                f"{_fmt(c['rel_diff'])} | {_fmt(c['tol'])} | {mark} | {note} |"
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
    a = np.asarray(a)
    b = np.asarray(b)
    if a.shape != b.shape:
        raise ValueError(f"cannot compare arrays of shapes {a.shape} and {b.shape}")
    scale = np.max(np.abs(b)) if b.size else 0.0
    if scale == 0:
        raise ValueError("reference array is identically zero: a relative difference is undefined")
    return float(np.max(np.abs(a - b)) / scale)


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
