"""What two executions of a chapter must have in common.

Every notebook is seeded, so two executions with the same parameters on the
same machine and BLAS kernel must write *byte-identical* results JSON
(:func:`compare_results` with ``same_kernel=True``).

Under another OpenBLAS kernel (``OPENBLAS_CORETYPE=Sandybridge`` against the
CPU's Haswell-class default, say) floating-point sums are grouped differently
and computed values may change in their last digits; the scorecard must not.
So, between two kernels (``same_kernel=False``):

* identical: the notebook and profile, the claim ids and their order, the
  thesis targets, ``thesis_typo``, the type of every value, boolean values,
  and **the pass/fail verdict of every claim** (:func:`verdict_differences`);
* close: the computed numbers ``value``, ``rel_diff``, ``reference`` and
  ``tol`` (a bound may itself be computed, e.g. "below the Case-2 error") may
  move by at most :data:`KERNEL_FRACTION` of the claim's tolerance band
  (:func:`kernel_band`): a kernel may use up 1 % of the room a claim has
  before its verdict would change, plus the 10-significant-digit rounding of
  the JSON.  A result that moves more than that is sensitive to round-off
  (chaotic, a fit on a flat valley, or judged on a knife's edge) and must be
  reported as what it is (issue 11), not left to pass on one machine and fail
  on another;
* not compared: the ``note``, which explains a claim to the reader and may
  quote computed numbers at display precision or a solver's termination
  message (both legitimately kernel-dependent).
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

__all__ = ["KERNEL_FRACTION", "JSON_ROUNDING", "kernel_band", "verdict_differences", "compare_results"]

#: The share of a claim's tolerance band that a change of BLAS kernel may use.
KERNEL_FRACTION = 0.01
#: Relative rounding of the numbers in a results JSON (10 significant digits).
JSON_ROUNDING = 1e-9

_NUMERIC_FIELDS = ("value", "rel_diff", "reference", "tol")
_NOT_COMPARED = ("note",)


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def kernel_band(claim: Mapping[str, Any]) -> float:
    """How far a change of BLAS kernel may move a claim's computed numbers.

    Parameters
    ----------
    claim : mapping
        One claim of a results JSON (``value``, ``thesis``, ``tol``, optional
        ``reference`` and ``thesis_typo``).

    Returns
    -------
    float
        The allowed ``|value_1 - value_2|``: :data:`KERNEL_FRACTION` of the
        claim's tolerance band -- ``tol * |target|`` when the claim has a
        target (the thesis value, or the ``reference`` of a thesis typo), and
        for a bound ``value <= tol`` the larger of ``|tol|`` and the distance
        ``|tol - value|`` to the bound (an error measure far below its bound,
        or a pole far left of the axis) -- and never less than the JSON's
        rounding of the value.
    """
    value = claim.get("value")
    tol = claim.get("tol")
    target = claim.get("reference") if claim.get("thesis_typo") else claim.get("thesis")
    numeric = _is_number(value) and math.isfinite(value)
    rounding = JSON_ROUNDING * abs(value) if numeric else 0.0
    if not _is_number(tol):
        return max(rounding, 1e-6 * abs(value) if numeric else 0.0)
    if _is_number(target):
        room = abs(float(tol)) * abs(target)
    else:
        room = max(abs(float(tol)), abs(float(tol) - value) if numeric else 0.0)
    return max(KERNEL_FRACTION * room, rounding)


def _claims(results: Mapping[str, Any]) -> dict[str, Mapping[str, Any]]:
    return {c["id"]: c for c in results.get("claims", [])}


def verdict_differences(first: Mapping[str, Any], second: Mapping[str, Any]) -> list[str]:
    """Claim ids whose pass/fail differs between two results (or that only one has).

    Parameters
    ----------
    first, second : mapping
        Two results JSON documents of the same notebook.

    Returns
    -------
    list of str
        ``"<id>: pass True -> False"`` or ``"<id>: only in first|second"``,
        in the first document's claim order.
    """
    a, b = _claims(first), _claims(second)
    out = []
    for cid, ca in a.items():
        if cid not in b:
            out.append(f"{cid}: only in first")
        elif ca.get("pass") != b[cid].get("pass"):
            out.append(f"{cid}: pass {ca.get('pass')} -> {b[cid].get('pass')}")
    out += [f"{cid}: only in second" for cid in b if cid not in a]
    return out


def compare_results(first: Mapping[str, Any], second: Mapping[str, Any], same_kernel: bool) -> list[str]:
    """The differences between two executions that should not be there.

    Parameters
    ----------
    first, second : mapping
        Two results JSON documents (see :mod:`cfs_support.results`).
    same_kernel : bool
        ``True``: the two ran under the same BLAS kernel and must be equal in
        every field.  ``False``: they ran under different kernels; computed
        numbers may differ within :func:`kernel_band`, everything else must be
        equal (see the module docstring).

    Returns
    -------
    list of str
        One line per offending claim or field (empty: as reproducible as
        required).
    """
    problems: list[str] = []
    for key in ("notebook", "profile"):
        if first.get(key) != second.get(key):
            problems.append(f"{key}: {first.get(key)!r} != {second.get(key)!r}")
    ids_a = [c["id"] for c in first.get("claims", [])]
    ids_b = [c["id"] for c in second.get("claims", [])]
    if ids_a != ids_b:
        only_a = [i for i in ids_a if i not in set(ids_b)]
        only_b = [i for i in ids_b if i not in set(ids_a)]
        problems.append(f"claim ids differ: only in first {only_a[:10]}, only in second {only_b[:10]}"
                        + ("" if only_a or only_b else " (same ids, other order)"))
    a, b = _claims(first), _claims(second)
    for cid in ids_a:
        if cid not in b:
            continue
        ca, cb = a[cid], b[cid]
        if same_kernel:
            if ca != cb:
                fields = sorted(k for k in set(ca) | set(cb) if ca.get(k) != cb.get(k))
                problems.append(f"{cid}: {', '.join(f'{k} {ca.get(k)!r} -> {cb.get(k)!r}' for k in fields)}")
            continue
        bad = []
        for k in sorted(set(ca) | set(cb)):
            if k in _NOT_COMPARED:
                continue
            va, vb = ca.get(k), cb.get(k)
            if k in _NUMERIC_FIELDS and _is_number(va) and _is_number(vb):
                band = max(min(kernel_band(ca), kernel_band(cb)), JSON_ROUNDING * abs(va))
                if k == "rel_diff":  # rel_diff = |value - thesis| / |thesis| moves by the value's band over |thesis|
                    thesis = ca.get("thesis")
                    band = band / abs(thesis) if _is_number(thesis) and thesis != 0 else band
                    band += JSON_ROUNDING * abs(va)
                if not (math.isfinite(va) and math.isfinite(vb)):
                    if not (va == vb or (math.isnan(va) and math.isnan(vb))):
                        bad.append(f"{k} {va!r} -> {vb!r}")
                elif abs(va - vb) > band:
                    bad.append(f"{k} {va!r} -> {vb!r} (moved {abs(va - vb):.3g} > band {band:.3g})")
            elif va != vb or type(va) is not type(vb):
                bad.append(f"{k} {va!r} -> {vb!r}")
        if bad:
            problems.append(f"{cid}: " + "; ".join(bad))
    return problems
