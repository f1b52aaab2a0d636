"""Calibration of the truth simulators to the thesis's physical facts (issue 14).

The truth simulators (:mod:`cfs_support.truth.cfs`, :mod:`cfs_support.truth.str2`)
stand in for the hardware.  They are only as faithful as the physical facts they
were built from, and a truth tuned to the very numbers a claim scores proves
nothing with that claim.  This module makes the calibration explicit:

* ``data/calibration_targets.yaml`` declares every independent physical fact the
  thesis gives for the CFS and Str2 hardware -- the 3.4 and 5.5.1 dimensions and
  masses, the hanging suspension, Table 3.3's identified frequencies, dampings
  and shapes, Table 5.5's mass-modified frequencies (as ratios modified /
  original), Str2's mass, length and modes in its fixtures, the attachment at
  the plate centre and the combined experiment's measured 4.7 and 11.0 rad/s
  (5.6) -- each with its source, value, unit and tolerance.  It also declares
  the thesis's **outcomes** (5.6's Case-1 vs Case-2 ordering, Table 5.6, 5.7,
  7.3's docked stability, the 10:1 reductions, mu levels), which are
  predictions and are never targets: :func:`load_targets` refuses a target
  scored by an outcome's claim or citing an outcome's table or figure.
* :func:`evaluate` computes the truth's value of every target and its residual
  (in tolerances); :func:`report_table` / :func:`report_markdown` tabulate it
  for the book.
* :func:`fit` adjusts a declared set of truth parameters (paths into the
  parameter dicts) to the declared targets with
  :func:`scipy.optimize.least_squares`, residuals scaled by the tolerances
  (``retune=True`` keeps Table 3.3 met exactly while masses move).
* :func:`mass_modification_bound` is the reason the Table 5.5 ratios are not
  met: a sum rule (the trace of the flexibility-mass product) that bounds
  what *any* pure mass addition can do to the nine frequencies of a structure
  of the CFS's mass, and what the hanging truss's gravity stiffening adds.

Only the truth side imports this module (it is inside the hard wall).
"""
from __future__ import annotations

import copy
import math
import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from . import cfs
from . import str2 as str2_truth
from .parameters import DATA_DIR

__all__ = [
    "TARGETS_FILE",
    "KINDS",
    "EVALUATORS",
    "Target",
    "Outcome",
    "TargetSet",
    "TargetResult",
    "CalibrationFit",
    "load_targets",
    "outcome_conflicts",
    "calibration_checks",
    "target_residual",
    "evaluate",
    "residual_vector",
    "report_table",
    "report_markdown",
    "get_parameter",
    "set_parameter",
    "fit",
    "MassModificationBound",
    "mass_modification_bound",
    "ADDED_MASS_PARAMETER",
    "calibrate_added_mass",
]

#: The committed declaration of targets and outcomes.
TARGETS_FILE = DATA_DIR / "calibration_targets.yaml"
#: Kinds of target: a number, a ratio of two thesis numbers, an interval, a label.
KINDS = ("value", "ratio", "interval", "label")


# ----------------------------------------------------------------------------
# declarations
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Target:
    """One declared physical fact of the thesis (a calibration target).

    Attributes
    ----------
    id, quantity : str
        Identifier and description.
    source : dict
        Where the thesis gives it (``section``, ``table``, ``figure``, ``page``).
    value : float, str or list
        As written in the thesis: a number (kind ``"value"``), ``[numerator,
        denominator]`` (``"ratio"``), ``[low, high]`` (``"interval"``) or a
        label (``"label"``).
    unit : str
    tolerance : dict
        ``{"rel": r}`` or ``{"abs": a}``.
    kind : str
    evaluator : dict
        ``{"name": <key of EVALUATORS>, **arguments}``.
    scored_by : tuple of str
        Claim ids of the book that compare the same quantity with the thesis.
    note : str
    """

    id: str
    quantity: str
    source: dict
    value: Any
    unit: str
    tolerance: dict
    kind: str
    evaluator: dict
    scored_by: tuple = ()
    note: str = ""

    @property
    def target(self) -> Any:
        """The number (or interval, or label) the truth is compared with."""
        if self.kind == "ratio":
            return float(self.value[0]) / float(self.value[1])
        if self.kind == "interval":
            return (float(self.value[0]), float(self.value[1]))
        if self.kind == "label":
            return str(self.value)
        return float(self.value)

    @property
    def scale(self) -> float:
        """The tolerance as an absolute amount (residuals are in these units)."""
        if "rel" in self.tolerance:
            ref = self.target
            if self.kind == "interval":
                ref = max(abs(ref[0]), abs(ref[1]))
            return float(self.tolerance["rel"]) * abs(ref)
        return float(self.tolerance["abs"])

    @property
    def numeric(self) -> bool:
        """True for targets a least-squares fit can use (a non-zero tolerance)."""
        return self.kind in ("value", "ratio", "interval") and self.scale > 0

    def source_text(self) -> str:
        """The source as printed in a report (e.g. ``"Table 5.5, 5.5.3, p. 100"``)."""
        s = self.source
        parts = []
        if "table" in s:
            parts.append(f"Table {s['table']}")
        if "figure" in s:
            figs = s["figure"] if isinstance(s["figure"], list) else [s["figure"]]
            parts.append("Fig. " + ", ".join(str(f) for f in figs))
        if "section" in s:
            parts.append(str(s["section"]))
        if "page" in s:
            parts.append(f"p. {s['page']}")
        return ", ".join(parts)


@dataclass(frozen=True)
class Outcome:
    """A result of the thesis the book must predict: never a calibration target.

    Attributes
    ----------
    id, what : str
    claims : tuple of str
        Regular expressions matched (``re.search``) against claim ids.
    tables, figures : tuple of str
        Thesis tables / figures that report the outcome.
    """

    id: str
    what: str
    claims: tuple = ()
    tables: tuple = ()
    figures: tuple = ()

    def matches_claim(self, claim_id: str) -> bool:
        """True if ``claim_id`` scores this outcome."""
        return any(re.search(p, claim_id) for p in self.claims)


@dataclass(frozen=True)
class TargetSet:
    """The declared targets, outcomes, assumptions and free parameters."""

    targets: tuple
    outcomes: tuple
    assumptions: dict = field(default_factory=dict)
    free_parameters: tuple = ()

    @property
    def ids(self) -> list[str]:
        """Target ids in declaration order."""
        return [t.id for t in self.targets]

    def __getitem__(self, target_id: str) -> Target:
        for t in self.targets:
            if t.id == target_id:
                return t
        raise KeyError(f"no calibration target {target_id!r}")

    def __len__(self) -> int:
        return len(self.targets)

    def select(self, ids: Iterable[str] | None) -> list[Target]:
        """The targets with the given ids (all if None), in declaration order.

        Raises
        ------
        KeyError
            For an unknown id.
        """
        if ids is None:
            return list(self.targets)
        ids = list(ids)
        known = set(self.ids)
        bad = [i for i in ids if i not in known]
        if bad:
            raise KeyError(f"unknown calibration target ids: {bad}")
        return [t for t in self.targets if t.id in set(ids)]

    def with_values(self, values: dict[str, Any]) -> TargetSet:
        """A copy whose targets ``values`` (id -> new value, kind ``"value"``) replace the thesis's.

        Used to build synthetic target sets (e.g. from a perturbed truth) to
        test the fit.  A ratio target given a number becomes a value target.
        """
        new = []
        for t in self.targets:
            if t.id in values:
                kind = "label" if t.kind == "label" else "value"
                t = replace(t, value=values[t.id], kind=kind)
            new.append(t)
        return replace(self, targets=tuple(new))


_REQUIRED = ("id", "quantity", "source", "value", "unit", "tolerance", "evaluator")


def _as_target(d: dict, k: int) -> Target:
    missing = [key for key in _REQUIRED if key not in d]
    if missing:
        raise ValueError(f"calibration target #{k + 1} ({d.get('id', '?')}) lacks {missing}")
    kind = d.get("kind", "value")
    if kind not in KINDS:
        raise ValueError(f"target {d['id']}: kind must be one of {KINDS}, got {kind!r}")
    tol = d["tolerance"]
    if not isinstance(tol, dict) or len(tol) != 1 or next(iter(tol)) not in ("rel", "abs") \
            or not np.isfinite(float(next(iter(tol.values())))) or float(next(iter(tol.values()))) < 0:
        raise ValueError(f"target {d['id']}: tolerance must be {{rel: r}} or {{abs: a}} with r, a >= 0, got {tol!r}")
    ev = d["evaluator"]
    if not isinstance(ev, dict) or ev.get("name") not in EVALUATORS:
        raise ValueError(f"target {d['id']}: unknown evaluator {ev!r}; known: {sorted(EVALUATORS)}")
    v = d["value"]
    if kind in ("ratio", "interval"):
        if not (isinstance(v, list) and len(v) == 2):
            raise ValueError(f"target {d['id']}: a {kind} needs a value [a, b], got {v!r}")
        if kind == "ratio" and float(v[1]) == 0:
            raise ValueError(f"target {d['id']}: ratio with a zero denominator")
    elif kind == "value" and not isinstance(v, (int, float)):
        raise ValueError(f"target {d['id']}: value must be a number, got {v!r}")
    return Target(id=str(d["id"]), quantity=str(d["quantity"]), source=dict(d["source"]), value=v,
                  unit=str(d["unit"]), tolerance=dict(tol), kind=kind, evaluator=dict(ev),
                  scored_by=tuple(d.get("scored_by", ()) or ()), note=str(d.get("note", "")))


def _as_list(x: Any) -> tuple:
    if x is None:
        return ()
    return tuple(str(v) for v in (x if isinstance(x, list) else [x]))


def outcome_conflicts(targets: Sequence[Target], outcomes: Sequence[Outcome]) -> list[str]:
    """Every way a target collides with an outcome (empty if none).

    A target collides with an outcome when a claim in its ``scored_by`` matches
    one of the outcome's claim patterns, or when it cites one of the outcome's
    tables or figures as its source.

    Parameters
    ----------
    targets : sequence of Target
    outcomes : sequence of Outcome

    Returns
    -------
    list of str
        One message per collision.
    """
    out = []
    for t in targets:
        tabs, figs = _as_list(t.source.get("table")), _as_list(t.source.get("figure"))
        for o in outcomes:
            for c in t.scored_by:
                if o.matches_claim(c):
                    out.append(f"target {t.id} is scored by claim {c}, which is outcome {o.id} ({o.what})")
            for tab in tabs:
                if tab in o.tables:
                    out.append(f"target {t.id} cites Table {tab}, which reports outcome {o.id}")
            for fig in figs:
                if fig in o.figures:
                    out.append(f"target {t.id} cites Fig. {fig}, which reports outcome {o.id}")
    return out


def calibration_checks(targets: TargetSet) -> dict[str, str]:
    """Claims of the book that score a calibration target: checks, not predictions.

    A claim comparing a truth-derived number with the very thesis value the
    truth is calibrated to shows the calibration worked; it predicts nothing.
    The book should label these claims so.

    Parameters
    ----------
    targets : TargetSet

    Returns
    -------
    dict
        Claim id -> id of the target it checks.
    """
    return {c: t.id for t in targets.targets for c in t.scored_by}


def load_targets(path: str | Path | None = None) -> TargetSet:
    """Read and check the declared calibration targets and outcomes.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        YAML file (default ``data/calibration_targets.yaml``).

    Returns
    -------
    TargetSet

    Raises
    ------
    ValueError
        If the file is missing, a target is malformed, ids repeat, or a target
        collides with an outcome (an outcome is a prediction, never a target).
    """
    import yaml

    path = Path(TARGETS_FILE if path is None else path)
    if not path.exists():
        raise ValueError(f"calibration target file {path} does not exist")
    data = yaml.safe_load(path.read_text())
    if not isinstance(data, dict) or "targets" not in data or "outcomes" not in data:
        raise ValueError(f"calibration target file {path} needs 'targets' and 'outcomes' lists")
    targets = tuple(_as_target(d, k) for k, d in enumerate(data["targets"]))
    ids = [t.id for t in targets]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    if dup:
        raise ValueError(f"calibration target ids repeat: {dup}")
    outcomes = tuple(Outcome(id=str(o["id"]), what=str(o.get("what", "")), claims=_as_list(o.get("claims")),
                             tables=_as_list(o.get("tables")), figures=_as_list(o.get("figures")))
                     for o in data["outcomes"])
    bad = outcome_conflicts(targets, outcomes)
    if bad:
        raise ValueError("outcomes may not be calibration targets: " + "; ".join(bad))
    return TargetSet(targets=targets, outcomes=outcomes, assumptions=dict(data.get("assumptions") or {}),
                     free_parameters=tuple(data.get("free_parameters") or ()))


# ----------------------------------------------------------------------------
# evaluators: the truth's value of each kind of target
# ----------------------------------------------------------------------------
class _Model:
    """The truth configuration being evaluated, with a per-evaluation cache."""

    def __init__(self, cfs_params, str2_params, gravity_stiffening, assumptions):
        self.p = cfs.parameters_or_default(cfs_params)
        self._s = str2_params
        self.gravity_stiffening = bool(gravity_stiffening)
        self.assumptions = assumptions
        self._cache = {}

    @property
    def s(self):
        """Str2 parameters, read only if a Str2 target is evaluated."""
        if self._s is None:
            self._s = str2_truth.load_parameters()
        return self._s

    def cached(self, key, fun):
        if key not in self._cache:
            self._cache[key] = fun()
        return self._cache[key]

    def modes(self, mass=0.0):
        return self.cached(("modes", mass), lambda: cfs.modal_properties(
            self.p, mass_at_bottom_centre=mass, gravity_stiffening=self.gravity_stiffening and mass > 0))


def _component(p, name):
    for c in p["components"]:
        if c["name"] == name:
            return c
    raise ValueError(f"the CFS parameters have no component {name!r}")


def _plate_geometry(m: _Model, plate: int) -> tuple[float, float]:
    """(thickness, cut-out side) of a platform implied by its mass and inertia.

    A triangular plate of side ``a`` with a concentric triangle of side ``b``
    cut out has ``J / m = (a^2 + b^2) / 12`` and ``m = rho t (sqrt 3 / 4)(a^2 - b^2)``.
    """
    c = _component(m.p, f"plate{plate}")
    a = float(m.p["geometry"]["side"])
    rho = float(m.assumptions.get("aluminium_density", {}).get("value", 2700.0))
    mass, J = float(c["mass"]), float(c.get("inertia", 0.0))
    b2 = max(12.0 * J / mass - a * a, 0.0)
    t = mass / (rho * math.sqrt(3.0) / 4.0 * (a * a - b2))
    return t, math.sqrt(b2)


def _sensor_axis_angle(m: _Model) -> float:
    ang = []
    for s in m.p["sensors"]:
        d = np.asarray(s["direction"], float)
        a = abs(math.degrees(math.atan2(d[1], d[0]))) % 180.0
        ang.append(min(a, 180.0 - a))
    return float(max(ang))


def _bolted_modes(m: _Model) -> np.ndarray:
    def f():
        import scipy.linalg as sla
        a = str2_truth.str2_bolted_mdk(m.s, m.p)
        return np.sqrt(np.abs(sla.eigh(a["K"], a["M"], eigvals_only=True)))
    return m.cached(("bolted",), f)


def _case_mode(m: _Model, target: Target, case, direction, modification_mass, band, fixture="today"):
    modes = m.cached(("case", case, direction, modification_mass, tuple(band), fixture), lambda: str2_truth.case_modes(
        case, modification_mass=modification_mass, direction=direction, params=m.s, band=tuple(band),
        fixture=fixture))
    w = np.array([md["omega"] for md in modes], float)
    if w.size == 0:
        return float("nan")
    return float(w[np.argmin(np.abs(w - target.target))])    # mode pairing: nearest in the band


def _clamped(m: _Model, direction):
    w = np.asarray(m.cached(("clamped",), lambda: str2_truth.clamped_modes(m.s, damped=False))[f"dir{direction}"])
    return w[w > 0]


#: Evaluator name -> ``f(model, target, **arguments)`` giving the truth's value.
EVALUATORS: dict[str, Callable[..., Any]] = {
    "cfs.height": lambda m, t: float(m.p["geometry"]["height"]),
    "cfs.side": lambda m, t: float(m.p["geometry"]["side"]),
    "cfs.n_bays": lambda m, t: float(len(m.p["bays"])),
    "cfs.plate_thickness": lambda m, t, plate: _plate_geometry(m, plate)[0],
    "cfs.plate_cutout": lambda m, t, plate: _plate_geometry(m, plate)[1],
    "cfs.total_mass": lambda m, t: float(cfs.mass_budget(m.p)["total"]),
    "cfs.gravity": lambda m, t: float(m.p["gravity"]),
    "cfs.sensor_axis_angle": lambda m, t: _sensor_axis_angle(m),
    "cfs.sensor_platforms": lambda m, t: ",".join(str(s["platform"]) for s in m.p["sensors"]),
    "cfs.pm_pole_hz": lambda m, t: min(float(m.p["proof_mass_loop"]["p1"]),
                                       float(m.p["proof_mass_loop"]["p2"])) / (2 * math.pi),
    "cfs.pm_pole_rad": lambda m, t: min(float(m.p["proof_mass_loop"]["p1"]), float(m.p["proof_mass_loop"]["p2"])),
    "cfs.omega": lambda m, t, mode: float(m.modes()["omega"][mode - 1]),
    "cfs.zeta": lambda m, t, mode: float(m.modes()["zeta"][mode - 1]),
    "cfs.shape": lambda m, t, mode: str(m.modes()["shape"][mode - 1]),
    "cfs.massmod_ratio": lambda m, t, mode, mass: float(m.modes(mass)["undamped_omega"][mode - 1]
                                                        / m.modes()["undamped_omega"][mode - 1]),
    "cfs.attachment_offset": lambda m, t: float(np.hypot(*m.p.get("bottom_centre", {"position": [0, 0]})["position"])),
    "str2.total_mass": lambda m, t: float(str2_truth.mass_budget(m.s)["total"]),
    "str2.length": lambda m, t: float(sum(b["height"] for b in m.s["blocks"]) + m.s["strips"]["free_length"]),
    "str2.mass_ratio": lambda m, t: float(str2_truth.mass_budget(m.s)["total"] / cfs.mass_budget(m.p)["total"]),
    "str2.accelerometer_mass": lambda m, t: float(np.mean([a["mass"] for a in m.s["accelerometers"]])),
    "str2.clamped_mode": lambda m, t, direction: float(np.min(_clamped(m, direction))),
    "str2.clamped_modes_in_band": lambda m, t, direction, band: float(np.sum(
        (_clamped(m, direction) >= band[0]) & (_clamped(m, direction) <= band[1]))),
    "str2.case_mode": _case_mode,
    "str2.bolted_first_pair": lambda m, t: float(np.mean(_bolted_modes(m)[:2])),
    "str2.bolted_flexible_mode": lambda m, t: float(m.cached(("flex",), lambda: str2_truth.bolted_flexible_mode(
        m.s, m.p))[0]),
}


# ----------------------------------------------------------------------------
# evaluation and report
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class TargetResult:
    """The truth's value of one target and how far it is from the thesis.

    Attributes
    ----------
    target : Target
    truth : float or str
        The truth's value (``nan`` if the evaluator found nothing, e.g. no mode
        in the band).
    residual : float
        ``(truth - target) / tolerance`` for values and ratios; for an interval
        the distance outside it in tolerances of its width (0 inside); for a
        label 0 or ``inf``.  ``nan`` if ``truth`` is nan.
    within : bool
        ``|residual| <= 1`` (exact equality for a zero tolerance).
    """

    target: Target
    truth: Any
    residual: float
    within: bool


def target_residual(t: Target, value: Any) -> tuple[float, bool]:
    """Residual (in tolerances) of a truth value against a target, and whether it is within.

    See :class:`TargetResult` for the definition per kind.

    Parameters
    ----------
    t : Target
    value : float or str

    Returns
    -------
    (float, bool)
    """
    if t.kind == "label":
        ok = str(value) == t.target
        return (0.0 if ok else math.inf), ok
    value = float(value)
    if not np.isfinite(value):
        return float("nan"), False
    if t.kind == "interval":
        lo, hi = t.target
        dist = max(lo - value, 0.0, value - hi)
        if t.scale > 0:              # a tolerance beyond the interval's ends
            return dist / t.scale, dist <= t.scale
        width = hi - lo              # exact interval: residual in widths, for the report
        r = dist / width if width > 0 else (0.0 if dist == 0 else math.inf)
        return r, dist == 0
    err = value - t.target
    if t.scale == 0:
        return (0.0 if err == 0 else math.copysign(math.inf, err)), err == 0
    r = err / t.scale
    return r, abs(r) <= 1.0


def evaluate(targets: TargetSet | None = None, cfs_params: dict[str, Any] | None = None,
             str2_params: dict[str, Any] | None = None, gravity_stiffening: bool = True,
             ids: Iterable[str] | None = None) -> list[TargetResult]:
    """Evaluate the truth on the declared targets.

    Parameters
    ----------
    targets : TargetSet, optional
        Declared targets (default :func:`load_targets`).
    cfs_params, str2_params : dict, optional
        Truth parameters (defaults: the committed files).
    gravity_stiffening : bool
        Evaluate mass-modified targets with the added mass's weight in the bay
        tensions (:func:`cfs_support.truth.cfs.build_mdk`); default True (the
        truth's default: the hardware hangs).  False: a pure mass
        modification.
    ids : iterable of str, optional
        Evaluate only these targets.

    Returns
    -------
    list of TargetResult
        In declaration order.
    """
    ts = load_targets() if targets is None else targets
    model = _Model(cfs_params, str2_params, gravity_stiffening, ts.assumptions)
    out = []
    for t in ts.select(ids):
        args = {k: v for k, v in t.evaluator.items() if k != "name"}
        value = EVALUATORS[t.evaluator["name"]](model, t, **args)
        r, ok = target_residual(t, value)
        out.append(TargetResult(target=t, truth=value, residual=r, within=bool(ok)))
    return out


def residual_vector(results: Sequence[TargetResult]) -> np.ndarray:
    """Residuals (in tolerances) of the numeric targets, for a least-squares fit.

    Targets with a zero tolerance and labels are left out (structural facts,
    not fit); a target the truth cannot evaluate (nan) counts as 1e3
    tolerances, so a fit moves away from it.
    """
    r = [res.residual for res in results if res.target.numeric]
    return np.array([x if np.isfinite(x) else 1e3 for x in r], float)


def report_table(results: Sequence[TargetResult]) -> list[dict[str, Any]]:
    """Rows of the calibration report: one per target.

    Returns
    -------
    list of dict
        ``id``, ``quantity``, ``source``, ``thesis`` (the target as printed),
        ``truth``, ``unit``, ``tolerance``, ``residual`` (in tolerances),
        ``within``, ``scored_by``.
    """
    rows = []
    for res in results:
        t = res.target
        if t.kind == "ratio":
            thesis = f"{t.value[0]}/{t.value[1]} = {t.target:.5g}"
        elif t.kind == "interval":
            thesis = f"[{t.value[0]}, {t.value[1]}]"
        else:
            thesis = str(t.value)
        unit = "" if t.unit == "1" else f" {t.unit}"
        tol = f"{t.tolerance['rel'] * 100:g} %" if "rel" in t.tolerance else f"{t.tolerance['abs']:g}{unit}"
        truth = res.truth if isinstance(res.truth, str) else float(res.truth)
        rows.append({"id": t.id, "quantity": t.quantity, "source": t.source_text(), "thesis": thesis,
                     "truth": truth, "unit": t.unit, "tolerance": tol, "residual": float(res.residual),
                     "within": res.within, "scored_by": ", ".join(t.scored_by)})
    return rows


def report_markdown(results: Sequence[TargetResult]) -> str:
    """The calibration report as a Markdown table (for the book)."""
    head = "| target | source | thesis | truth | unit | tolerance | residual | within |"
    lines = [head, "|" + "---|" * 8]
    for r in report_table(results):
        truth = r["truth"] if isinstance(r["truth"], str) else f"{r['truth']:.5g}"
        lines.append(f"| {r['id']} | {r['source']} | {r['thesis']} | {truth} | {r['unit']} | {r['tolerance']} "
                     f"| {r['residual']:+.2f} | {'yes' if r['within'] else '**no**'} |")
    n_ok = sum(r["within"] for r in report_table(results))
    lines.append("")
    lines.append(f"{n_ok} of {len(results)} targets within tolerance.")
    return "\n".join(lines)


# ----------------------------------------------------------------------------
# fit
# ----------------------------------------------------------------------------
def _walk(params: dict, path: str):
    parts = path.split(".")
    node = params
    for tok in parts[:-1]:
        node = _step(node, tok, path)
    return node, parts[-1]


def _step(node, tok, path):
    if isinstance(node, list):
        if re.fullmatch(r"-?\d+", tok):
            return node[int(tok)]
        for item in node:
            if isinstance(item, dict) and item.get("name") == tok:
                return item
        raise ValueError(f"parameter path {path!r}: no list entry named {tok!r}")
    if isinstance(node, dict) and tok in node:
        return node[tok]
    raise ValueError(f"parameter path {path!r}: no entry {tok!r}")


def _split(name: str) -> tuple[str, str]:
    if ":" not in name:
        raise ValueError(f"parameter {name!r} must be 'cfs:<path>' or 'str2:<path>'")
    which, path = name.split(":", 1)
    if which not in ("cfs", "str2"):
        raise ValueError(f"parameter {name!r} must start with 'cfs:' or 'str2:'")
    return which, path


def get_parameter(params: dict[str, Any], path: str) -> Any:
    """Value at a dotted path in a truth parameter dict.

    List entries are addressed by index or, for lists of dicts, by their
    ``"name"`` (e.g. ``"bays.1.k_u"``, ``"components.cable_clamp_p3.mass"``,
    ``"proof_mass_loop.p1"``).

    Raises
    ------
    ValueError
        If the path does not exist.
    """
    node, last = _walk(params, path)
    return _step(node, last, path)


def set_parameter(params: dict[str, Any], path: str, value: Any) -> None:
    """Set the value at a dotted path (see :func:`get_parameter`) in place."""
    node, last = _walk(params, path)
    if isinstance(node, list):
        node[int(last)] = value
    elif isinstance(node, dict) and last in node:
        node[last] = value
    else:
        raise ValueError(f"parameter path {path!r}: no entry {last!r}")


@dataclass
class CalibrationFit:
    """Result of :func:`fit`.

    Attributes
    ----------
    parameters : list of str
        Fitted parameter names (``"cfs:<path>"`` / ``"str2:<path>"``).
    initial, values : numpy.ndarray
        Parameter values before and after.
    ids : list of str
        Targets fitted.
    before, after : list of TargetResult
        Evaluation of the fitted targets before and after.
    cost : float
        ``0.5 * sum(residual**2)`` after the fit (residuals in tolerances).
    converged : bool
        True only if ``least_squares`` reports convergence.
    message : str
    nfev : int
    cfs_params, str2_params : dict
        The fitted parameter dicts (copies).
    """

    parameters: list
    initial: np.ndarray
    values: np.ndarray
    ids: list
    before: list
    after: list
    cost: float
    converged: bool
    message: str
    nfev: int
    cfs_params: dict
    str2_params: dict


def fit(parameters: Sequence[str], targets: TargetSet | None = None, ids: Iterable[str] | None = None,
        cfs_params: dict[str, Any] | None = None, str2_params: dict[str, Any] | None = None,
        gravity_stiffening: bool = True, max_factor: float = 10.0, max_nfev: int = 200,
        retune: bool = False) -> CalibrationFit:
    """Fit declared truth parameters to declared targets (least squares in tolerances).

    Each parameter must be positive; it is fitted as ``p0 * exp(x)`` with
    ``|x| <= log(max_factor)``.  The residuals are those of
    :func:`residual_vector` (each target's error divided by its tolerance).

    Parameters
    ----------
    parameters : sequence of str
        ``"cfs:<path>"`` or ``"str2:<path>"`` (see :func:`get_parameter`).
    targets : TargetSet, optional
        Default :func:`load_targets`.
    ids : iterable of str, optional
        Targets to fit (default: every numeric target of the simulators whose
        parameters are fitted: ``cfs.*`` for ``cfs:`` parameters, ``str2.*``
        for ``str2:`` ones).
    cfs_params, str2_params : dict, optional
        Starting parameters (defaults: the committed files); not modified.
    gravity_stiffening : bool
        See :func:`evaluate`.
    max_factor : float
        Bound on the change of each parameter (a factor).
    max_nfev : int
        Function-evaluation budget of the fit.
    retune : bool
        After every change of the CFS parameters, re-solve the nine bay
        stiffnesses so that Table 3.3's frequencies stay met exactly
        (:func:`cfs_support.truth.cfs.tune_parameters` with
        ``warm_start=True``); use it when fitting masses or geometry, not
        when fitting the stiffnesses themselves.

    Returns
    -------
    CalibrationFit

    Raises
    ------
    ValueError
        For an unknown or non-positive parameter, or no numeric target to fit.
    """
    ts = load_targets() if targets is None else targets
    parameters = list(parameters)
    if not parameters:
        raise ValueError("fit needs at least one parameter")
    if not (max_factor > 1):
        raise ValueError(f"max_factor must exceed 1, got {max_factor!r}")
    p_cfs = copy.deepcopy(cfs.parameters_or_default(cfs_params))
    p_str2 = copy.deepcopy(str2_truth.load_parameters() if str2_params is None else str2_params)
    sets = {"cfs": p_cfs, "str2": p_str2}
    paths = [_split(n) for n in parameters]
    x0 = []
    for (which, path), name in zip(paths, parameters):
        v = get_parameter(sets[which], path)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0 or not np.isfinite(v):
            raise ValueError(f"parameter {name} must be a finite positive number to be fitted, got {v!r}")
        x0.append(float(v))
    x0 = np.array(x0)
    if ids is None:
        spaces = {w for w, _ in paths}
        ids = [t.id for t in ts.targets if t.numeric and t.id.split(".")[0] in spaces]
    ids = [t.id for t in ts.select(ids) if t.numeric]
    if not ids:
        raise ValueError("no numeric target to fit (zero-tolerance targets and labels are not fitted)")

    def apply(x):
        for (which, path), v in zip(paths, x0 * np.exp(x)):
            set_parameter(sets[which], path, float(v))
        if retune and any(w == "cfs" for w, _ in paths):
            tuned = cfs.tune_parameters(sets["cfs"], warm_start=True)
            for b, tb in zip(sets["cfs"]["bays"], tuned["bays"]):
                b.update({k: tb[k] for k in ("k_u", "k_v", "k_theta")})

    n_res = len(residual_vector(evaluate(ts, p_cfs, p_str2, gravity_stiffening, ids)))

    def resid(x):
        try:
            apply(x)
        except ValueError:                  # no stiffness branch meets Table 3.3 here
            return np.full(n_res, 1e3)
        return residual_vector(evaluate(ts, p_cfs, p_str2, gravity_stiffening, ids))

    before = evaluate(ts, p_cfs, p_str2, gravity_stiffening, ids)
    lim = math.log(max_factor)
    r = least_squares(resid, np.zeros(len(x0)), bounds=(-lim, lim), x_scale=1.0, xtol=1e-12, ftol=1e-12,
                      gtol=1e-12, max_nfev=max_nfev)
    apply(r.x)
    after = evaluate(ts, p_cfs, p_str2, gravity_stiffening, ids)
    return CalibrationFit(parameters=parameters, initial=x0, values=x0 * np.exp(r.x), ids=ids, before=before,
                          after=after, cost=float(r.cost), converged=bool(r.success and r.status > 0),
                          message=str(r.message), nfev=int(r.nfev), cfs_params=p_cfs, str2_params=p_str2)


# ----------------------------------------------------------------------------
# why Table 5.5 is not met: the mass-modification sum rule
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class MassModificationBound:
    """The trace sum rule for a mass added at the bottom-plate centre (Table 5.5).

    For any linear conservative model, ``sum_k 1/omega_k**2 = trace(K^-1 M)``.
    A point mass ``m`` at a point with displacement map ``c`` (no rotary
    inertia) and no stiffness change gives exactly
    ``sum_k (1/omega'_k**2 - 1/omega_k**2) = m c^T K^-1 c`` (``m`` times the
    static flexibility there).  If that point is the most flexible one of
    the structure (true at the free end of a hanging chain, and for every
    model whose platforms carry no rotary inertia about horizontal axes),
    ``trace(K^-1 M) <= M_moving c^T K^-1 c`` per direction, so the pure-mass
    change of the trace is at least ``m S / M_moving`` with ``S`` the
    bending part of ``sum 1/omega**2`` (Table 3.3).  Stiffening (the added
    weight in the hanging truss's tensions) lowers the change.

    Attributes (s^2 unless noted)
    ----------
    thesis : float
        Table 5.5's change of ``sum 1/omega**2`` (its ratios applied to
        Table 3.3's frequencies).
    pure_mass_lower_bound : float
        ``m S_bending / M_moving``: the least change any pure mass addition
        can make to a structure of this moving mass.
    truth_pure_mass, truth_gravity : float
        The truth's change without / with the weight in the tensions.
    first_pair_ratio_bound : float
        The largest mean ratio modified/original of modes 1-2 that the pure
        mass bound allows when modes 3-9 take Table 5.5's ratios (1).
    thesis_first_pair_ratio : float
        Table 5.5's mean ratio of modes 1-2 (1).
    stiffening_needed : float
        The least decrease of the trace change (s^2) that a stiffness
        increase must make to bring the pure-mass bound down to the thesis
        (``pure_mass_lower_bound - thesis``; zero if the bound allows it).
    gravity_stiffening_effect : float
        What the truth's gravity stiffening actually removes
        (``truth_pure_mass - truth_gravity``).
    moving_mass, mass : float
        kg.
    """

    thesis: float
    pure_mass_lower_bound: float
    truth_pure_mass: float
    truth_gravity: float
    first_pair_ratio_bound: float
    thesis_first_pair_ratio: float
    stiffening_needed: float
    gravity_stiffening_effect: float
    moving_mass: float
    mass: float


def mass_modification_bound(targets: TargetSet | None = None,
                            cfs_params: dict[str, Any] | None = None) -> MassModificationBound:
    """Evaluate the mass-modification sum rule on the truth and on Table 5.5.

    Parameters
    ----------
    targets : TargetSet, optional
        Declared targets (default :func:`load_targets`): Table 3.3's
        frequencies (``cfs.table_3_3.freq_k``) and Table 5.5's ratios
        (``cfs.table_5_5.ratio_k``, whose evaluator gives the added mass).
    cfs_params : dict, optional
        CFS truth parameters (default: the committed file).

    Returns
    -------
    MassModificationBound

    Raises
    ------
    ValueError
        If the target set lacks the Table 3.3 or Table 5.5 targets.
    """
    ts = load_targets() if targets is None else targets
    p = cfs.parameters_or_default(cfs_params)
    try:
        w = np.array([ts[f"cfs.table_3_3.freq_{k}"].target for k in range(1, 10)], float)
        rat_t = [ts[f"cfs.table_5_5.ratio_{k}"] for k in range(1, 10)]
    except KeyError as exc:
        raise ValueError(f"the target set lacks a Table 3.3 / 5.5 target: {exc}") from exc
    rat = np.array([t.target for t in rat_t], float)
    m = float(rat_t[0].evaluator["mass"])
    shapes = [ts[f"cfs.table_3_3.shape_{k}"].target if f"cfs.table_3_3.shape_{k}" in ts.ids else
              cfs.TABLE_3_3_SHAPES[k - 1] for k in range(1, 10)]
    bend = np.array([s == "bending" for s in shapes])
    thesis = float(np.sum(1.0 / (rat * w) ** 2 - 1.0 / w ** 2))
    M_mov = float(cfs.mass_budget(p)["moving"])
    bound = m * float(np.sum(1.0 / w[bend] ** 2)) / M_mov
    # the largest first-pair ratio the bound allows with modes 3-9 as measured
    rest = float(np.sum((1.0 / (rat * w) ** 2 - 1.0 / w ** 2)[2:]))
    need12 = bound - rest                          # what modes 1-2 must take together
    from scipy.optimize import brentq
    f12 = lambda r: float(np.sum(1.0 / (r * w[:2]) ** 2 - 1.0 / w[:2] ** 2)) - need12  # noqa: E731
    r_bound = brentq(f12, 1e-3, 1.0) if need12 > 0 else 1.0

    def trace_change(grav):
        w0 = cfs.modal_properties(p, gravity_stiffening=grav)["undamped_omega"]
        w1 = cfs.modal_properties(p, mass_at_bottom_centre=m, gravity_stiffening=grav)["undamped_omega"]
        return float(np.sum(1.0 / w1 ** 2 - 1.0 / w0 ** 2))

    pure, grav = trace_change(False), trace_change(True)
    return MassModificationBound(thesis=thesis, pure_mass_lower_bound=bound, truth_pure_mass=pure,
                                 truth_gravity=grav, first_pair_ratio_bound=float(r_bound),
                                 thesis_first_pair_ratio=float(np.mean(rat[:2])),
                                 stiffening_needed=max(bound - thesis, 0.0),
                                 gravity_stiffening_effect=pure - grav, moving_mass=M_mov, mass=m)


#: The calibrated property of the laboratory modification mass (see :func:`calibrate_added_mass`).
ADDED_MASS_PARAMETER = "cfs:added_mass.radius_of_gyration"


def calibrate_added_mass(cfs_params: dict[str, Any] | None = None, targets: TargetSet | None = None,
                         start: float = 0.03) -> CalibrationFit:
    """Fit the modification mass's radius of gyration to Table 5.5's nine ratios.

    The 0.953 kg of 5.5.3 is a body at the bottom-plate centre, not a point:
    its polar inertia ``m r_g**2`` lowers the torsion modes while its weight
    (gravity stiffening) raises them; bending modes do not see it.  The
    thesis does not describe the mass's shape, so ``r_g`` is fitted (with
    :func:`fit`, residuals in the targets' tolerances) to the declared
    targets ``cfs.table_5_5.ratio_1..9`` - physical measurements of the
    hardware, not outcomes.  The fitted ``r_g`` is rounded to 0.1 mm.  A
    fitted ``r_g`` of a few centimetres is a steel disc of about a hand's
    width; the book reports the value.

    Parameters
    ----------
    cfs_params : dict, optional
        Tuned CFS truth parameters (default: the committed file).
    targets : TargetSet, optional
        Declared targets (default :data:`TARGETS_FILE`).
    start : float
        Starting radius of gyration (m), positive.

    Returns
    -------
    CalibrationFit
        ``cfs_params`` holds the calibrated copy.
    """
    if not (isinstance(start, (int, float)) and math.isfinite(start) and start > 0):
        raise ValueError(f"start must be a positive length (m), got {start!r}")
    p = copy.deepcopy(cfs.parameters_or_default(cfs_params))
    p.setdefault("added_mass", {})["radius_of_gyration"] = float(start)
    ts = load_targets() if targets is None else targets
    ids = [f"cfs.table_5_5.ratio_{k}" for k in range(1, 10)]
    f = fit([ADDED_MASS_PARAMETER], ts, ids=ids, cfs_params=p)
    if not f.converged:
        return f
    # the fit stops at least_squares' tolerance (r_g reproducible to ~1e-6 relative, depending on the
    # start); a length is meaningful to 0.1 mm, and rounding to it makes tools/make_data.py's
    # regenerated files bit-reproducible (a start-dependent last digit would move the FRFs)
    q = copy.deepcopy(f.cfs_params)
    q["added_mass"]["radius_of_gyration"] = round(float(q["added_mass"]["radius_of_gyration"]), 4)
    f = replace(f, cfs_params=q)
    return f
