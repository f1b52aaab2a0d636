"""Measured FRF sets as Universal File Format type-58 files (via pyuff).

A MIMO FRF set ``H`` of shape ``(nf, ny, nu)`` is stored as one UFF 58
"function at nodal DOF" record per channel pair (output i, input j), so that
other modal-analysis tools can read the simulated measurements of thesis
3.5.  Each record carries

* ``func_type = 4`` (frequency response function);
* the response (output) and reference (input) *entity names* (the channel
  names, at most 10 characters, no blanks), *node numbers* and *direction
  codes* (UFF: 1..3 = +X..+Z, 4..6 = +RX..+RZ, negative for minus; a
  uniaxial accelerometer or a strut actuator is given direction 1 of a node
  whose local x-axis is its sensitive axis - the node/direction metadata is
  for other tools, the reader identifies channels by name);
* the abscissa in Hz (UFF convention; converted from and to rad/s) or in
  rad/s, stated in the abscissa units label (record 8), the ordinate as
  complex double precision;
* the response form in the ordinate (numerator) specific data type of
  record 9: displacement (8), velocity (11) or acceleration (12), i.e.
  receptance, mobility or accelerance (``'inertance'`` in
  :mod:`cfs_support.modal`), and the input quantity in the ordinate
  denominator type of record 10 (force 13, ...);
* ``id1`` = description, ``id2`` = ``"<output>/<input>"``, ``id4`` = units.

:func:`read_frf_uff` reads the form and the abscissa units back
(``return_meta=True``), so a file written by another tool is read in rad/s
with its response form known.  Arrays stored as ``(n_out, n_freq, n_in)``
are accepted and returned through an explicit ``layout`` argument
(:func:`cfs_support.validation.frd_layout`).

By default files are written in the binary variant ("58b"), which stores
doubles exactly; ``binary=False`` writes ASCII (pyuff writes the abscissa
with 6 significant digits and the data with 12, so an ASCII round trip is
accurate to about 1e-5 in frequency and 1e-11 in H).
"""
from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from .validation import FRD_LAYOUT, as_frd_array, as_frequency_grid, frd_layout

__all__ = ["write_frf_uff", "read_frf_uff", "FORM_OF_QUANTITY", "QUANTITY_OF_FORM"]

_SPEC = {"acceleration": 12, "force": 13, "displacement": 8, "velocity": 11,
         "moment": 13, "unknown": 0}
_QUANTITY_OF_CODE = {8: "displacement", 11: "velocity", 12: "acceleration", 13: "force", 0: "unknown",
                     1: "general", 9: "reaction force"}
#: response form (:data:`cfs_support.modal.FORMS`) of an FRF whose ordinate numerator is this quantity
FORM_OF_QUANTITY = {"displacement": "receptance", "velocity": "mobility", "acceleration": "inertance"}
#: ordinate quantity written for a response form, with the usual aliases of the forms
QUANTITY_OF_FORM = {"receptance": "displacement", "compliance": "displacement",
                    "dynamic flexibility": "displacement", "dynamic_flexibility": "displacement",
                    "mobility": "velocity", "inertance": "acceleration", "accelerance": "acceleration"}
_HZ_LABELS = {"hz", "hertz", "1/s", "cps"}
_RAD_LABELS = {"rad/s", "rad/sec", "rad s^-1", "rad/s.", "radians/s", "radian/s", "rps(rad)"}
_IGNORED_TYPES = (151, 164)       # header and units records may precede the data


def _check_names(names, n, what):
    names = [str(nm) for nm in names]
    if len(names) != n:
        raise ValueError(f"{len(names)} {what} names given but H has {n} {what}s")
    for nm in names:
        if not nm or len(nm) > 10 or any(c.isspace() for c in nm):
            raise ValueError(
                f"{what} name {nm!r} must be 1-10 characters without blanks (UFF entity name)")
    if len(set(names)) != len(names):
        raise ValueError(f"{what} names are not unique: {names}")
    return names


def _check_nodes(nodes, n, default_start, what):
    if nodes is None:
        return [(default_start + k, 1) for k in range(n)]
    nodes = list(nodes)
    if len(nodes) != n:
        raise ValueError(f"{len(nodes)} {what} nodes given for {n} {what}s")
    out = []
    for item in nodes:
        try:
            node, direc = int(item[0]), int(item[1])
        except (TypeError, ValueError, IndexError) as exc:
            raise ValueError(f"{what} node {item!r} must be a pair (node, direction)") from exc
        if node < 0 or not (1 <= abs(direc) <= 6):
            raise ValueError(f"{what} node {item!r}: node must be >= 0 and direction in +-1..6")
        out.append((node, direc))
    return out


def _output_quantity(output_quantity, form):
    if form is None:
        return "acceleration" if output_quantity is None else output_quantity
    key = str(form).strip().lower()
    if key not in QUANTITY_OF_FORM:
        raise ValueError(f"unknown response form {form!r}; use one of {sorted(QUANTITY_OF_FORM)}")
    q = QUANTITY_OF_FORM[key]
    if output_quantity is not None and output_quantity != q:
        raise ValueError(f"form={form!r} means output quantity {q!r}, but output_quantity={output_quantity!r}")
    return q


def _abscissa_units(units):
    key = str(units).strip().lower()
    if key in _HZ_LABELS:
        return "Hz"
    if key in _RAD_LABELS:
        return "rad/s"
    raise ValueError(f"abscissa_units must be 'Hz' or 'rad/s', got {units!r}")


def write_frf_uff(path: str | Path, omega: ArrayLike, H: ArrayLike, input_names: Sequence[str],
                  output_names: Sequence[str], input_nodes: Sequence[tuple[int, int]] | None = None,
                  output_nodes: Sequence[tuple[int, int]] | None = None,
                  input_quantities: Sequence[str] | None = None, output_quantity: str | None = None,
                  description: str = "CFS simulated FRF", binary: bool = True, *, form: str | None = None,
                  abscissa_units: str = "Hz", layout: str | None = None) -> Path:
    """Write a MIMO FRF set as UFF type-58 records (one per channel pair).

    Parameters
    ----------
    path : str or Path
        File to (over)write.
    omega : array_like, shape (nf,)
        Frequencies in rad/s (strictly increasing).
    H : array_like, shape (nf, ny, nu)
        FRF data.
    input_names, output_names : sequence of str
        Channel names (1-10 characters, no blanks, unique).
    input_nodes, output_nodes : sequence of (int, int), optional
        ``(node, direction)`` per channel; defaults: inputs 101.., outputs
        1.., direction +1.
    input_quantities : sequence of str, optional
        Per input: ``"force"`` (default), ``"displacement"``, ``"moment"``...
        (ordinate-denominator specific data type).
    output_quantity : str, optional
        Ordinate-numerator data type: ``"acceleration"`` (the default when
        ``form`` is not given either), ``"velocity"``, ``"displacement"``.
    description : str
        Written to ``id1`` (at most 80 characters).
    binary : bool
        Binary 58b (exact doubles, default) or ASCII.
    form : str, optional
        Response form instead of ``output_quantity``: ``'receptance'``
        (aliases ``'compliance'``, ``'dynamic flexibility'``),
        ``'mobility'``, ``'inertance'`` (alias ``'accelerance'``).
    abscissa_units : {'Hz', 'rad/s'}
        Units of the abscissa written to the file (label of record 8).
    layout : str, optional
        Axis order of ``H`` (:func:`cfs_support.validation.frd_layout`),
        e.g. ``'ny,nf,nu'`` for an ``(n_out, n_freq, n_in)`` array.
    """
    import pyuff

    w = as_frequency_grid(omega)
    H = as_frd_array(H, nf=w.size, layout=layout)
    output_quantity = _output_quantity(output_quantity, form)
    units = _abscissa_units(abscissa_units)
    if w.size < 2:
        raise ValueError("a UFF 58 record needs at least 2 frequencies")
    nf, ny, nu = H.shape
    input_names = _check_names(input_names, nu, "input")
    output_names = _check_names(output_names, ny, "output")
    in_nodes = _check_nodes(input_nodes, nu, 101, "input")
    out_nodes = _check_nodes(output_nodes, ny, 1, "output")
    if input_quantities is None:
        input_quantities = ["force"] * nu
    input_quantities = list(input_quantities)
    if len(input_quantities) != nu:
        raise ValueError(f"{len(input_quantities)} input quantities given for {nu} inputs")
    for q in list(input_quantities) + [output_quantity]:
        if q not in _SPEC:
            raise ValueError(f"unknown quantity {q!r}; use one of {sorted(_SPEC)}")
    if len(description) > 80:
        raise ValueError("description must be at most 80 characters (UFF id line)")
    path = Path(path)
    if path.exists():
        path.unlink()
    x = w / (2 * np.pi) if units == "Hz" else w
    uf = pyuff.UFF(str(path))
    sets = []
    for j in range(nu):
        for i in range(ny):
            sets.append({
                "type": 58, "binary": 1 if binary else 0,
                "func_type": 4, "rsp_node": out_nodes[i][0], "rsp_dir": out_nodes[i][1],
                "ref_node": in_nodes[j][0], "ref_dir": in_nodes[j][1],
                "rsp_ent_name": output_names[i], "ref_ent_name": input_names[j],
                "id1": description, "id2": f"{output_names[i]}/{input_names[j]}",
                "id3": "cfs_support.uff", "id4": f"{output_quantity}/{input_quantities[j]} SI",
                "id5": f"abscissa {units}",
                "x": x, "data": H[:, i, j].astype(complex),
                "abscissa_spacing": 0, "abscissa_spec_data_type": 18,
                "abscissa_axis_units_lab": units,
                "ordinate_spec_data_type": _SPEC[output_quantity],
                "orddenom_spec_data_type": _SPEC[input_quantities[j]],
            })
    uf.write_sets(sets, mode="add")
    return path


def read_frf_uff(path: str | Path, *, layout: str | None = None, return_meta: bool = False) -> tuple:
    """Read a MIMO FRF set written as UFF type-58 records.

    Parameters
    ----------
    path : str or Path
    layout : str, optional
        Axis order of the returned ``H`` (:func:`cfs_support.validation.frd_layout`);
        default ``'nf,ny,nu'``; ``'ny,nf,nu'`` returns ``(n_out, n_freq, n_in)``.
    return_meta : bool
        Also return a dict of what the headers state (see below).

    Returns
    -------
    omega : ndarray, shape (nf,)
        Frequencies in rad/s (converted from Hz unless the abscissa units
        label of the records says rad/s).
    H : ndarray, shape (nf, ny, nu) (or as ``layout``)
    input_names, output_names : list of str
        In order of first appearance in the file.
    meta : dict, only if ``return_meta``
        ``form`` (``'receptance'``, ``'mobility'``, ``'inertance'``, or
        ``None`` when the ordinate type is not a displacement, velocity or
        acceleration), ``output_quantity``, ``input_quantities`` (per input),
        ``abscissa_units`` (``'Hz'`` or ``'rad/s'``), ``abscissa_units_stated``
        (False when the label was blank and the UFF convention, Hz, was
        assumed), ``description`` (id1 of the first record).

    Raises
    ------
    ValueError
        Missing file, a record that is not a type-58 FRF (other than UFF
        151/164 header/units records), a duplicated or missing channel pair,
        records with different frequency grids or lengths, records whose
        ordinate types or abscissa units disagree, an abscissa that is not a
        frequency in Hz or rad/s.
    """
    import pyuff

    axes = frd_layout(layout)
    path = Path(path)
    if not path.exists():
        raise ValueError(f"UFF file {path} does not exist")
    try:
        uf = pyuff.UFF(str(path))
        types = list(uf.get_set_types())
        sets = uf.read_sets() if types else []
    except Exception as exc:      # pyuff raises assorted errors on malformed files
        raise ValueError(f"{path} is not a readable UFF file: {exc}") from exc
    if isinstance(sets, dict):
        sets = [sets]
    recs = []
    for k, s in enumerate(sets):
        t = int(s.get("type", types[k] if k < len(types) else -1))
        if t in _IGNORED_TYPES:
            continue
        if t != 58:
            raise ValueError(f"record {k} of {path} is UFF type {t}, expected type 58 (FRF)")
        if int(s.get("func_type", -1)) != 4:
            raise ValueError(
                f"record {k} of {path} has function type {s.get('func_type')}, "
                f"expected 4 (frequency response function)")
        recs.append((k, s))
    if not recs:
        raise ValueError(f"{path} holds no type-58 FRF records")

    def name(s, which):
        ent = str(s.get(f"{which}_ent_name", "")).strip()
        if ent and ent != "NONE":
            return ent
        return f"n{int(s[f'{which}_node'])}d{int(s[f'{which}_dir'])}"

    inputs, outputs, table = [], [], {}
    x0 = None
    out_q, in_q, units = {}, {}, {}
    for k, s in recs:
        i_nm, o_nm = name(s, "ref"), name(s, "rsp")
        x = np.asarray(s["x"], float)
        data = np.asarray(s["data"])
        if x.shape != data.shape:
            raise ValueError(f"record {k} ({o_nm}/{i_nm}) has {x.size} abscissae but {data.size} values")
        if x0 is None:
            x0 = x
        elif x.shape != x0.shape:
            raise ValueError(
                f"record {k} ({o_nm}/{i_nm}) has {x.size} frequencies, the first record has {x0.size}")
        elif not np.array_equal(x, x0):
            raise ValueError(
                f"record {k} ({o_nm}/{i_nm}) has a frequency grid different from the first record "
                f"(max difference {np.max(np.abs(x - x0)):.3g} Hz)")
        if (o_nm, i_nm) in table:
            raise ValueError(f"channel pair {o_nm}/{i_nm} appears twice (records {table[(o_nm, i_nm)][0]} and {k})")
        table[(o_nm, i_nm)] = (k, data)
        if i_nm not in inputs:
            inputs.append(i_nm)
        if o_nm not in outputs:
            outputs.append(o_nm)
        out_q[k] = _QUANTITY_OF_CODE.get(int(s.get("ordinate_spec_data_type", 0) or 0), "unknown")
        in_q.setdefault(i_nm, _QUANTITY_OF_CODE.get(int(s.get("orddenom_spec_data_type", 0) or 0), "unknown"))
        units[k] = _record_units(s, k, path)
    missing = [f"{o}/{i}" for i in inputs for o in outputs if (o, i) not in table]
    if missing:
        raise ValueError(f"{path} lacks the channel pair(s) {', '.join(missing)} "
                         f"(outputs {outputs} x inputs {inputs} expected)")
    if len(set(out_q.values())) > 1:
        kinds = sorted(set(out_q.values()))
        raise ValueError(f"the records of {path} mix ordinate types {kinds}: one FRF set must have one "
                         f"response form (receptance, mobility or accelerance)")
    if len({u for u, _ in units.values()}) > 1:
        raise ValueError(f"the records of {path} mix abscissa units {sorted({u for u, _ in units.values()})}")
    unit, stated = units[recs[0][0]]
    H = np.empty((x0.size, len(outputs), len(inputs)), complex)
    for (o, i), (_, data) in table.items():
        H[:, outputs.index(o), inputs.index(i)] = data
    omega = as_frequency_grid(2 * np.pi * x0 if unit == "Hz" else x0, name="frequency grid of the file")
    H = as_frd_array(H, nf=omega.size, name="FRF data of the file")
    if axes != FRD_LAYOUT:
        H = np.transpose(H, [FRD_LAYOUT.index(a) for a in axes])
    if not return_meta:
        return omega, H, inputs, outputs
    q = out_q[recs[0][0]]
    meta = {"form": FORM_OF_QUANTITY.get(q), "output_quantity": q,
            "input_quantities": [in_q[i] for i in inputs], "abscissa_units": unit,
            "abscissa_units_stated": stated, "description": str(recs[0][1].get("id1", "")).strip(),
            "layout": ",".join(axes)}
    return omega, H, inputs, outputs, meta


def _record_units(s, k, path):
    """``('Hz' | 'rad/s', stated)`` of a record's abscissa (record 8)."""
    spec = int(s.get("abscissa_spec_data_type", 18) or 0)
    if spec not in (0, 18):
        raise ValueError(f"record {k} of {path} has abscissa data type {spec}, expected 18 (frequency)")
    label = str(s.get("abscissa_axis_units_lab", "") or "").strip()
    if not label or label.upper() == "NONE":
        return "Hz", False
    try:
        return _abscissa_units(label), True
    except ValueError:
        raise ValueError(f"record {k} of {path} has abscissa units {label!r}; expected Hz or rad/s") from None
