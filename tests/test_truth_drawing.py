"""Tests of cfs_support.truth.drawing: the testbed's geometry, parts and mode shapes (truth side)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cfs_support.truth import cfs, drawing as dr
from cfs_support.truth import str2 as str2_truth


@pytest.fixture(scope="module")
def geo():
    return dr.cfs_geometry()


def test_truss_geometry_matches_the_simulator_parameters(geo):
    p = cfs.parameters_or_default()
    side, height = p["geometry"]["side"], p["geometry"]["height"]
    X = geo["nodes"]
    for lev in range(4):
        V = X[3 * lev: 3 * lev + 3]
        d = [np.linalg.norm(V[k] - V[(k + 1) % 3]) for k in range(3)]
        np.testing.assert_allclose(d, side, rtol=1e-12)          # equilateral, side 0.4064 m
    assert math.isclose(X[0, 2] - X[9, 2], height, rel_tol=1e-12)   # ceiling to bottom platform
    # every sensor and proof mass sits at a mid-side of its platform, as the parameter file says
    for s, ps in zip(geo["sensors"], p["sensors"]):
        np.testing.assert_allclose(s["point"][:2], ps["position"])
        V = X[3 * s["platform"]: 3 * s["platform"] + 3, :2]
        mids = 0.5 * (V + np.roll(V, -1, axis=0))
        assert np.min(np.linalg.norm(mids - s["point"][:2], axis=1)) < 1e-12
    # voice coils are the bay-1 diagonals: from the ceiling to platform 1
    for vc in geo["voice_coils"]:
        top, bot = vc["strut"]
        assert X[top, 2] == X[0, 2] and X[bot, 2] == X[3, 2]


def test_str2_hangs_from_the_port_with_its_length(geo):
    sp = str2_truth.load_parameters()
    s = geo["str2"]
    port_z = geo["port"]["point"][2]
    z = geo["nodes"][[i for i, _, _ in s["body_nodes"]], 2]
    assert math.isclose(port_z - z.min(), s["total_length"], rel_tol=1e-12)
    assert math.isclose(z.max(), port_z, rel_tol=1e-12)
    assert math.isclose(s["free_length"], sp["strips"]["free_length"])


def test_platform_motion_moves_its_vertices_rigidly(geo):
    """A unit x translation of platform 1 moves its three vertices by (1, 0, 0); a twist moves them
    perpendicular to their radius by the radius."""
    q = np.zeros(9)
    q[0] = 1.0
    d = dr._cfs_node_motion(geo, q)
    np.testing.assert_allclose(d[3:6], [[1.0, 0.0, 0.0]] * 3)
    assert not np.any(d[:3]) and not np.any(d[6:12])
    q = np.zeros(9)
    q[8] = 1.0   # twist of platform 3
    d = dr._cfs_node_motion(geo, q)
    V = geo["nodes"][9:12]
    np.testing.assert_allclose(np.sum(d[9:12, :2] * V[:, :2], axis=1), 0.0, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(d[9:12], axis=1), np.linalg.norm(V[:, :2], axis=1))


def test_hermite_strip_is_exact_at_the_ends_and_rigid_for_a_translation():
    ub, ut = np.array([0.1, -0.2]), np.array([0.3, 0.4])
    sb, st = np.array([0.5, 0.0]), np.array([-0.5, 1.0])
    pts = dr.hermite_points(ub, sb, ut, st, 0.3, 7)
    np.testing.assert_allclose(pts[0], ub)
    np.testing.assert_allclose(pts[-1], ut)
    same = dr.hermite_points(ub, np.zeros(2), ub, np.zeros(2), 0.3, 5)
    np.testing.assert_allclose(same, np.tile(ub, (5, 1)), atol=1e-15)
    with pytest.raises(ValueError, match="two end points"):
        dr.hermite_points(ub, sb, ut, st, 0.3, 1)


def test_mode_shapes_are_the_simulators_modes():
    m = dr.cfs_mode_shapes()
    mp = cfs.modal_properties()
    np.testing.assert_allclose(m["omega"], mp["omega"])
    assert len(m["displacements"]) == 9
    for d in m["displacements"]:
        assert math.isclose(np.max(np.linalg.norm(d, axis=1)), 1.0, rel_tol=1e-12)
        assert not np.any(d[:3])               # the ceiling does not move
    # a torsion mode moves the platform centres (almost) not at all, a bending mode does
    shapes = m["shape"]
    centres = [m["geometry"]["platform_centres"][k] for k in (1, 2, 3)]
    t = shapes.index("torsion")
    b = shapes.index("bending")
    assert np.max(np.abs(m["displacements"][t][centres])) < 0.1 * np.max(np.abs(m["displacements"][b][centres]))


def test_bolted_modes_agree_with_the_str2_simulator():
    b = dr.bolted_mode_shapes()
    a = str2_truth.str2_bolted_mdk()
    import scipy.linalg as sla

    w = np.sqrt(np.abs(sla.eigh(a["K"], a["M"], eigvals_only=True)))
    np.testing.assert_allclose(b["omega"], w)
    assert np.all((b["str2_fraction"] >= 0) & (b["str2_fraction"] <= 1 + 1e-12))
    # the Str2 flexible mode carries most of its energy in Str2
    k = int(np.argmax(b["str2_fraction"][b["omega"] < 45]))
    assert b["str2_fraction"][k] > 0.5


def test_projection_is_linear():
    rng = np.random.default_rng(0)
    x, d = rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    np.testing.assert_allclose(dr.project(x + d), dr.project(x) + dr.project(d), atol=1e-14)


def test_parts_lists_close_the_simulators_mass_budgets():
    parts = dr.parts_list()
    assert math.isclose(sum(r["mass"] for r in parts[:-1]), parts[-1]["mass"], rel_tol=1e-12)
    assert math.isclose(parts[-1]["mass"], cfs.mass_budget()["total"], rel_tol=1e-12)
    s2 = dr.str2_parts_list()
    assert math.isclose(sum(r["mass"] for r in s2[:-1]), s2[-1]["mass"], rel_tol=1e-12)


def test_mode_table_marks_the_close_pairs():
    rows = dr.mode_table()
    assert [r["pair"] for r in rows[:2]] == [2, 1]
    assert rows[2]["pair"] is None
    w = [r["omega"] for r in rows]
    assert math.isclose(rows[0]["split"], (w[1] - w[0]) / w[0], rel_tol=1e-12)
