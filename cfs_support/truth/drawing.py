"""Drawing data of the truth simulators: geometry, parts and mode shapes (truth side).

The book's "testbed" chapter draws the CFS (thesis 3.4, Fig. 3.7) and Str2
(5.5.1, Fig. 5.5) *as the truth simulators build them*: everything here is
read from the simulators' parameter files and matrices
(:mod:`cfs_support.truth.cfs`, :mod:`cfs_support.truth.str2`), never from an
identified model, and every drawing is labelled :data:`TRUTH_LABEL`.  Like the
rest of :mod:`cfs_support.truth` this module is behind the hard wall: no
estimation code imports it.

Geometry.  The truss's nodes are the three vertices of the ceiling and of
platforms 1-3 (the triangle of :func:`cfs_support.truth.cfs.default_parameters`:
vertex 0 at 210 deg, vertex 1 at 330 deg, vertex 2 at 90 deg on the circle of
radius ``longeron_radius``, so side 0 is parallel to the structure x-axis),
at heights ``z = H - k L`` (ceiling ``k = 0``, ``z`` up).  A platform's
``(x, y, theta)`` moves a point ``p`` of it by
``(x - theta p_y, y + theta p_x, 0)`` (small rotations, eq. 4.7 linearised).
Str2 hangs from the bottom-plate centre (the ports of 5.5.3-5.6): mass #1's
top face at platform 3, the two strips, mass #2; direction 1 = CFS x,
direction 2 = CFS y (the simulator's assumption).  A point at offset
``(px, py, pz)`` from the c.g. of mass ``k`` moves by
``(u_k + pz phi_k - py theta, v_k + pz psi_k + px theta)``; the strips between
the blocks are drawn with the cubic (Hermite) shape of a beam element from the
face displacements and slopes.

Mode shapes are node displacements (``n_nodes x 3``, SI) of the undamped
modes of the simulator's ``M``, ``K``; :func:`cfs_mode_shapes` (the CFS alone,
Table 3.3) and :func:`bolted_mode_shapes` (Str2 bolted to the CFS, 5.5.4-5.6).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
import scipy.linalg as sla

from . import cfs
from . import str2 as str2_truth

__all__ = [
    "TRUTH_LABEL", "PAIRS", "cfs_geometry", "project", "scene", "cfs_mode_shapes", "bolted_mode_shapes",
    "hermite_points", "parts_list", "str2_parts_list", "mode_table",
]

#: The label every drawing of this module carries.
TRUTH_LABEL = "truth simulator (cfs_support.truth) - not an identified model"

#: The close mode pairs of the CFS (Table 3.3: two bending directions of each bending mode).
PAIRS = ((1, 2), (4, 5), (7, 8))

_VERTEX_ANGLES = (210.0, 330.0, 90.0)
_N_STRIP = 8  # points along each drawn strip


def _vertices(R: float) -> np.ndarray:
    ang = np.deg2rad(_VERTEX_ANGLES)
    return R * np.column_stack([np.cos(ang), np.sin(ang)])


def _platform_z(params: dict[str, Any]) -> np.ndarray:
    g = params["geometry"]
    return float(g["height"]) - float(g["bay_height"]) * np.arange(4)


def cfs_geometry(params: dict[str, Any] | None = None, str2_params: dict[str, Any] | None = None,
                 with_str2: bool = True) -> dict[str, Any]:
    """Nodes, members, sensors, actuators and ports of the CFS (and Str2) as the truth builds them.

    Parameters
    ----------
    params : dict, optional
        CFS truth parameters (default ``data/cfs_truth.json``).
    str2_params : dict, optional
        Str2 truth parameters (default ``data/str2_truth.json``).
    with_str2 : bool
        Hang Str2 from the bottom-plate centre (the combined test of 5.5.4).

    Returns
    -------
    dict
        ``nodes`` (n x 3, m), ``names`` (n labels), ``members`` (list of dicts
        ``{"kind", "nodes": [i, j, ...]}``; kinds ``longeron``, ``diagonal``,
        ``voice_coil``, ``plate``, ``ceiling``, ``str2_block``, ``str2_strip``),
        ``sensors``, ``voice_coils``, ``proof_masses`` (dicts with ``name``,
        ``platform``, ``point`` (3,), ``direction`` (3,)), ``port`` (the
        bottom-plate centre with its input/output names), ``str2`` (its
        dimensions, or None) and ``label``.
    """
    p = cfs.parameters_or_default(params)
    g = p["geometry"]
    V = _vertices(float(g["longeron_radius"]))
    z = _platform_z(p)
    nodes, names = [], []
    for lev in range(4):
        for k in range(3):
            nodes.append([V[k, 0], V[k, 1], z[lev]])
            names.append(f"{'ceiling' if lev == 0 else f'platform{lev}'}.v{k}")
    centre = {}
    for lev in (1, 2, 3):
        centre[lev] = len(nodes)
        nodes.append([0.0, 0.0, z[lev]])
        names.append(f"platform{lev}.centre")

    def vid(lev, k):
        return 3 * lev + k % 3

    members = []
    for lev in range(4):
        members.append({"kind": "ceiling" if lev == 0 else "plate",
                        "nodes": [vid(lev, 0), vid(lev, 1), vid(lev, 2), vid(lev, 0)]})
    for bay in (1, 2, 3):
        for k in range(3):
            members.append({"kind": "longeron", "nodes": [vid(bay - 1, k), vid(bay, k)]})
            # face k: from vertex k (top) to vertex k+1 (bottom); bay 1's are the voice coils (3.4.1)
            members.append({"kind": "voice_coil" if bay == 1 else "diagonal",
                            "nodes": [vid(bay - 1, k), vid(bay, k + 1)]})

    def on(platform, xy, direction, name):
        return {"name": name, "platform": int(platform),
                "point": np.array([float(xy[0]), float(xy[1]), z[int(platform)]]),
                "direction": np.array([float(direction[0]), float(direction[1]), 0.0])}

    sensors = [on(s["platform"], s["position"], s["direction"], s["name"]) for s in p["sensors"]]
    pms = [on(s["platform"], s["position"], s["direction"], s["name"]) for s in p["proof_masses"]]
    vcs = []
    for k, vc in enumerate(p["voice_coils"]):
        d = on(vc["platform"], vc["position"], vc["direction"], vc["name"])
        d["strut"] = [vid(0, k), vid(1, k + 1)]
        d["horizontal_fraction"] = float(vc.get("horizontal_fraction", 1.0))
        vcs.append(d)
    bc = p.get("bottom_centre", {"platform": 3, "position": [0.0, 0.0]})
    port = {"platform": int(bc["platform"]),
            "point": np.array([float(bc["position"][0]), float(bc["position"][1]), z[int(bc["platform"])]]),
            "inputs": tuple(cfs.PORT_INPUT_NAMES), "outputs": tuple(cfs.PORT_OUTPUT_NAMES)}
    out = {"nodes": np.array(nodes, float), "names": names, "members": members, "sensors": sensors,
           "voice_coils": vcs, "proof_masses": pms, "port": port, "str2": None, "label": TRUTH_LABEL,
           "platform_centres": centre, "platform_z": z}
    if with_str2:
        _add_str2(out, str2_truth.load_parameters() if str2_params is None else str2_params)
    return out


def _add_str2(geo: dict[str, Any], sp: dict[str, Any]) -> None:
    """Str2's blocks and strips hanging from the port (appends nodes and members)."""
    d = str2_truth.str2_mdk(sp)
    c1, c2 = float(d["c1"]), float(d["c2"])
    blk = sp["blocks"]
    s1, s2 = float(blk[0]["side"]) / 2, float(blk[1]["side"]) / 2
    lf = float(sp["strips"]["free_length"])
    yoff = float(sp["strips"]["y_offset"])
    x0, y0, ztop = geo["port"]["point"]
    z1 = ztop - c1                       # c.g. of mass #1
    z2 = ztop - 2 * c1 - lf - c2         # c.g. of mass #2
    nodes, names = list(geo["nodes"]), list(geo["names"])
    body = []   # (node index, mass k, offset from its c.g.)

    def add(name, k, off):
        nodes.append([x0 + off[0], y0 + off[1], (z1 if k == 1 else z2) + off[2]])
        names.append(name)
        body.append((len(nodes) - 1, k, np.asarray(off, float)))
        return len(nodes) - 1

    members = geo["members"]
    for k, (s, c) in ((1, (s1, c1)), (2, (s2, c2))):
        idx = {}
        for sx in (-1, 1):
            for sy in (-1, 1):
                for sz in (-1, 1):
                    idx[sx, sy, sz] = add(f"str2.mass{k}.corner", k, (sx * s, sy * s, sz * c))
        for a, b in (((-1, -1), (1, -1)), ((1, -1), (1, 1)), ((1, 1), (-1, 1)), ((-1, 1), (-1, -1))):
            for sz in (-1, 1):
                members.append({"kind": "str2_block", "nodes": [idx[a + (sz,)], idx[b + (sz,)]]})
            members.append({"kind": "str2_block", "nodes": [idx[a + (-1,)], idx[a + (1,)]]})
    strips = []
    for sy in (-1, 1):
        top = add("str2.strip.top", 1, (0.0, sy * yoff, -c1))
        bot = add("str2.strip.bottom", 2, (0.0, sy * yoff, c2))
        inner = []
        for j in range(1, _N_STRIP - 1):
            a, b = np.array(nodes[bot]), np.array(nodes[top])
            nodes.append(list(a + (b - a) * j / (_N_STRIP - 1)))
            names.append("str2.strip")
            inner.append(len(nodes) - 1)
        members.append({"kind": "str2_strip", "nodes": [bot] + inner + [top]})
        strips.append({"bottom": bot, "top": top, "inner": inner, "length": lf})
    geo["nodes"] = np.array(nodes, float)
    geo["names"] = names
    geo["str2"] = {"body_nodes": body, "strips": strips, "c1": c1, "c2": c2, "free_length": lf,
                   "y_offset": yoff, "mass1_cg": np.array([x0, y0, z1]), "mass2_cg": np.array([x0, y0, z2]),
                   "total_length": 2 * c1 + lf + 2 * c2}


def hermite_points(u_bottom: np.ndarray, slope_bottom: np.ndarray, u_top: np.ndarray, slope_top: np.ndarray,
                   length: float, n: int) -> np.ndarray:
    """Displacements of ``n`` equally spaced points of a beam element (cubic Hermite shape).

    Parameters
    ----------
    u_bottom, u_top : ndarray (..., 2)
        Lateral displacements of the element's ends (directions 1 and 2).
    slope_bottom, slope_top : ndarray (..., 2)
        ``du/dz`` at the ends.
    length : float
        Element length (m).
    n : int
        Number of points, ends included (``n >= 2``).

    Returns
    -------
    ndarray (n, ..., 2)
        From the bottom end (first) to the top end (last).
    """
    if n < 2:
        raise ValueError(f"need at least the two end points, got n={n}")
    xi = np.linspace(0.0, 1.0, n).reshape((n,) + (1,) * np.ndim(u_bottom))
    h1 = 1 - 3 * xi ** 2 + 2 * xi ** 3
    h2 = xi - 2 * xi ** 2 + xi ** 3
    h3 = 3 * xi ** 2 - 2 * xi ** 3
    h4 = -xi ** 2 + xi ** 3
    return h1 * u_bottom + h2 * length * slope_bottom + h3 * u_top + h4 * length * slope_top


def _cfs_node_motion(geo: dict[str, Any], q: np.ndarray) -> np.ndarray:
    """Node displacements (n x 3) of the CFS nodes for platform DOFs q (9,); Str2 nodes zero."""
    X = geo["nodes"]
    d = np.zeros_like(X)
    for lev in (1, 2, 3):
        x, y, th = q[3 * (lev - 1): 3 * lev]
        rows = list(range(3 * lev, 3 * lev + 3)) + [geo["platform_centres"][lev]]
        for i in rows:
            d[i, 0] = x - th * X[i, 1]
            d[i, 1] = y + th * X[i, 0]
    return d


def _str2_node_motion(geo: dict[str, Any], q2: np.ndarray, d: np.ndarray) -> None:
    """Add Str2's node displacements for its 9 DOFs q2 (``str2.DOF_NAMES`` order) to d (in place)."""
    s = geo["str2"]
    u = {1: q2[0], 2: q2[4]}
    phi = {1: q2[1], 2: q2[5]}
    v = {1: q2[2], 2: q2[6]}
    psi = {1: q2[3], 2: q2[7]}
    th = q2[8]
    for i, k, off in s["body_nodes"]:
        px, py, pz = off
        d[i, 0] = u[k] + pz * phi[k] - py * th
        d[i, 1] = v[k] + pz * psi[k] + px * th
    for st in s["strips"]:
        ub, ut = d[st["bottom"], :2], d[st["top"], :2]
        pts = hermite_points(ub, np.array([phi[2], psi[2]]), ut, np.array([phi[1], psi[1]]), st["length"],
                             len(st["inner"]) + 2)
        for j, i in enumerate(st["inner"], 1):
            d[i, :2] = pts[j]


def _normalised(d: np.ndarray) -> np.ndarray:
    peak = np.max(np.linalg.norm(d, axis=1))
    return d / peak if peak > 0 else d


def cfs_mode_shapes(params: dict[str, Any] | None = None, geometry: dict[str, Any] | None = None) -> dict[str, Any]:
    """The CFS's modes as node displacements (the CFS alone, Table 3.3).

    Parameters
    ----------
    params : dict, optional
        CFS truth parameters.
    geometry : dict, optional
        From :func:`cfs_geometry` (default: the CFS without Str2).

    Returns
    -------
    dict
        ``omega`` (rad/s), ``zeta``, ``shape`` (bending/torsion labels),
        ``torsion_fraction`` and ``displacements`` (list of n x 3 arrays, each
        scaled to a largest node motion of 1), ``geometry``.
    """
    geo = geometry if geometry is not None else cfs_geometry(params, with_str2=False)
    mp = cfs.modal_properties(params)
    Phi = np.asarray(mp["Phi"])
    disp = [_normalised(_cfs_node_motion(geo, Phi[:, m])) for m in range(Phi.shape[1])]
    return {"omega": np.asarray(mp["omega"], float), "zeta": np.asarray(mp["zeta"], float),
            "shape": list(mp["shape"]), "torsion_fraction": np.asarray(mp["torsion_fraction"], float),
            "displacements": disp, "geometry": geo}


def bolted_mode_shapes(params: dict[str, Any] | None = None, str2_params: dict[str, Any] | None = None,
                       geometry: dict[str, Any] | None = None) -> dict[str, Any]:
    """The undamped modes of Str2 bolted to the CFS (5.5.4-5.6) as node displacements.

    Parameters
    ----------
    params, str2_params : dict, optional
        CFS and Str2 truth parameters.
    geometry : dict, optional
        From :func:`cfs_geometry` with Str2 (default built here).

    Returns
    -------
    dict
        ``omega`` (rad/s, undamped), ``str2_fraction`` (share of each mode's
        kinetic energy in Str2), ``displacements`` (list of n x 3 arrays,
        largest node motion 1), ``geometry``.
    """
    sp = str2_truth.load_parameters() if str2_params is None else str2_params
    geo = geometry if geometry is not None else cfs_geometry(params, sp, with_str2=True)
    a = str2_truth.str2_bolted_mdk(sp, params)
    w2, R = sla.eigh(a["K"], a["M"])
    L = np.asarray(a["L"])
    keep = list(a["keep"])
    Mfull = np.asarray(a["M_full"])
    disp, frac = [], []
    n_cfs = L.shape[0] - len(keep)
    for m in range(R.shape[1]):
        qa = L @ R[:, m]
        q = qa[:n_cfs]
        q2 = np.zeros(len(str2_truth.DOF_NAMES))
        q2[keep] = qa[n_cfs:]
        d = _cfs_node_motion(geo, q)
        _str2_node_motion(geo, q2, d)
        disp.append(_normalised(d))
        ke = qa @ Mfull @ qa
        frac.append(float(qa[n_cfs:] @ Mfull[n_cfs:, n_cfs:] @ qa[n_cfs:] / ke) if ke > 0 else 0.0)
    return {"omega": np.sqrt(np.abs(w2)), "str2_fraction": np.array(frac), "displacements": disp, "geometry": geo}


def project(points: np.ndarray, azimuth_deg: float = 35.0, elevation_deg: float = 18.0) -> np.ndarray:
    """Axonometric projection of 3-D points (or displacements) to the drawing plane.

    Linear, so a displacement projects like a point: ``project(x + d) =
    project(x) + project(d)``.

    Parameters
    ----------
    points : ndarray (..., 3)
    azimuth_deg, elevation_deg : float
        View direction: rotation about the vertical axis, then tilt.

    Returns
    -------
    ndarray (..., 2)
        Horizontal and vertical (up) drawing coordinates.
    """
    a, e = math.radians(azimuth_deg), math.radians(elevation_deg)
    P = np.array([[math.cos(a), math.sin(a), 0.0],
                  [-math.sin(a) * math.sin(e), math.cos(a) * math.sin(e), math.cos(e)]])
    return np.asarray(points, float) @ P.T


def scene(geometry: dict[str, Any], azimuth_deg: float = 35.0, elevation_deg: float = 18.0) -> dict[str, Any]:
    """The projected drawing (2-D nodes and members) that an animation moves.

    Parameters
    ----------
    geometry : dict
        From :func:`cfs_geometry`.
    azimuth_deg, elevation_deg : float
        See :func:`project`.

    Returns
    -------
    dict
        ``nodes`` (n x 2), ``members`` (as in the geometry), ``azimuth_deg``,
        ``elevation_deg``.
    """
    return {"nodes": project(geometry["nodes"], azimuth_deg, elevation_deg), "members": geometry["members"],
            "azimuth_deg": azimuth_deg, "elevation_deg": elevation_deg}


def _group(name: str) -> str:
    import re

    if name.startswith("diagonal_b1_"):
        return "voice_coil_strut"
    return re.sub(r"(_?p?\d+|_[bvf]\d+|_top|_bot)+", "", name) or name


def parts_list(params: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """The CFS truth's mass budget, grouped by part (3.4, 5.5.1).

    Parameters
    ----------
    params : dict, optional
        CFS truth parameters.

    Returns
    -------
    list of dict
        ``part``, ``count`` (lumped items), ``mass`` (kg, total of the group),
        ``moving`` (kg on platforms 1-3), ``note`` (the first item's note);
        the last row is the total.
    """
    p = cfs.parameters_or_default(params)
    groups: dict[str, dict[str, Any]] = {}
    for c in p["components"]:
        key = _group(c["name"])
        g = groups.setdefault(key, {"part": key, "count": 0, "mass": 0.0, "moving": 0.0, "note": c.get("note", "")})
        g["count"] += 1
        g["mass"] += float(c["mass"])
        if int(c["platform"]) > 0:
            g["moving"] += float(c["mass"])
    rows = list(groups.values())
    budget = cfs.mass_budget(p)
    rows.append({"part": "total", "count": sum(r["count"] for r in rows), "mass": float(budget["total"]),
                 "moving": float(budget["moving"]), "note": "the ceiling's share (top half of bay 1) does not move"})
    return rows


def str2_parts_list(str2_params: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """Str2's mass budget (5.5.1: 1.48 kg): blocks, strips, accelerometers, fasteners.

    Parameters
    ----------
    str2_params : dict, optional
        Str2 truth parameters.

    Returns
    -------
    list of dict
        ``part``, ``mass`` (kg), ``note``; the last row is the total.
    """
    sp = str2_truth.load_parameters() if str2_params is None else str2_params
    b = str2_truth.mass_budget(sp)
    rows = [{"part": blk["name"], "mass": float(m), "note": blk.get("note", "")}
            for blk, m in zip(sp["blocks"], b["blocks"])]
    rows.append({"part": "strips", "mass": float(b["strips"]), "note": sp["strips"].get("note", "")})
    for acc, m in zip(sp["accelerometers"], b["accelerometers"]):
        rows.append({"part": acc["name"], "mass": float(m), "note": acc.get("note", "")})
    rows.append({"part": "fasteners", "mass": float(b["fasteners"]), "note": sp["fasteners"].get("note", "")})
    rows.append({"part": "total", "mass": float(b["total"]), "note": ""})
    return rows


def mode_table(params: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """The CFS truth's modes: frequency, damping, kind, torsion share, close pair.

    Parameters
    ----------
    params : dict, optional
        CFS truth parameters.

    Returns
    -------
    list of dict
        ``mode`` (1-based), ``omega`` (rad/s), ``hz``, ``zeta``, ``shape``,
        ``torsion_fraction``, ``pair`` (the partner mode of a close pair, or
        None) and ``split`` (relative frequency separation of the pair).
    """
    mp = cfs.modal_properties(params)
    w = np.asarray(mp["omega"], float)
    partner = {a: b for a, b in PAIRS} | {b: a for a, b in PAIRS}
    rows = []
    for m in range(w.size):
        k = m + 1
        j = partner.get(k)
        split = None if j is None or j > w.size else abs(w[j - 1] - w[m]) / min(w[j - 1], w[m])
        rows.append({"mode": k, "omega": float(w[m]), "hz": float(w[m] / (2 * math.pi)), "zeta": float(mp["zeta"][m]),
                     "shape": mp["shape"][m], "torsion_fraction": float(mp["torsion_fraction"][m]),
                     "pair": j, "split": split})
    return rows
