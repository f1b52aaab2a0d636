"""Tests of the CFS truth simulator (thesis 3.4-3.5, Table 3.3) and of the
committed data files it generates (tools/make_data.py)."""
import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest


from cfs_support import truth

ROOT = Path(__file__).resolve().parents[1]

# --- thesis targets, transcribed from Table 3.3 ("Experimental" column) ------
TABLE_3_3 = {  # mode: (frequency rad/s, damping fraction, shape)
    1: (5.557, 0.0118, "bending"),
    2: (5.602, 0.0107, "bending"),
    3: (10.2577, 0.0111, "torsion"),
    4: (14.04, 0.0190, "bending"),
    5: (14.50, 0.0190, "bending"),
    6: (22.81, 0.0186, "torsion"),
    7: (24.75, 0.0132, "bending"),
    8: (24.88, 0.0135, "bending"),
    9: (39.99, 0.0151, "torsion"),
}
TOTAL_MASS_5_5_1 = 7.78      # kg, 5.5.1 "primary structure's mass of approximately 7.78kg"
HEIGHT_3_4 = 2.32            # m
SIDE_3_4 = 0.4064            # m
MASS_5_5_3 = 0.953           # kg placed at the bottom-plate centre


def _sig4(x):
    return float(f"{x:.4g}")


@pytest.fixture(scope="module")
def params():
    return truth.load_parameters()


@pytest.fixture(scope="module")
def sys_nom(params):
    return truth.cfs_truth(params)


def _structural_poles(sys, n=9):
    lam = np.linalg.eigvals(sys.A)
    lam = lam[lam.imag > 0]
    lam = lam[np.argsort(np.abs(lam))]
    return lam[:n]


def test_state_space_modes_match_table_3_3(sys_nom):
    lam = _structural_poles(sys_nom)
    w = np.abs(lam)
    z = -lam.real / w
    for m, (wt, zt, _) in TABLE_3_3.items():
        assert _sig4(w[m - 1]) == _sig4(wt), f"mode {m} frequency {w[m - 1]} vs {wt}"
        assert _sig4(z[m - 1]) == _sig4(zt), f"mode {m} damping {z[m - 1]} vs {zt}"


def test_modal_properties_and_shapes_in_table_order(params):
    mp = truth.modal_properties(params)
    assert mp["shape"] == [v[2] for v in TABLE_3_3.values()]
    assert np.allclose(mp["omega"], [v[0] for v in TABLE_3_3.values()], rtol=1e-9)
    d = truth.build_mdk(params)
    Phi = mp["Phi"]
    assert np.allclose(Phi.T @ d["M"] @ Phi, np.eye(9), atol=1e-10)
    # classical damping: Phi^T D Phi is diagonal with 2 zeta w
    PDP = Phi.T @ d["D"] @ Phi
    assert np.allclose(PDP, np.diag(2 * mp["zeta"] * mp["omega"]), atol=1e-10)
    # torsion modes are torsion (>99 % of kinetic energy), bending ones are not
    tf = mp["torsion_fraction"]
    assert np.all(tf[[2, 5, 8]] > 0.99) and np.all(tf[[0, 1, 3, 4, 6, 7]] < 0.01)


def test_total_mass_geometry_and_bottom_mass(params):
    mb = truth.mass_budget(params)
    assert mb["total"] == pytest.approx(TOTAL_MASS_5_5_1, rel=1e-3)
    M = truth.build_mdk(params)["M"]
    assert np.trace(M[np.ix_([0, 3, 6], [0, 3, 6])]) == pytest.approx(mb["moving"], rel=1e-12)
    assert mb["moving"] < mb["total"]   # the top half of bay 1 sits on the ceiling
    g = params["geometry"]
    assert 3 * g["bay_height"] == pytest.approx(HEIGHT_3_4)
    assert g["side"] == SIDE_3_4
    M2 = truth.build_mdk(params, mass_at_bottom_centre=MASS_5_5_3, inertia_at_bottom_centre=0.0)["M"]
    dM = M2 - M
    assert dM[6, 6] == pytest.approx(MASS_5_5_3) and dM[7, 7] == pytest.approx(MASS_5_5_3)
    assert np.count_nonzero(np.abs(dM) > 1e-15) == 2
    # by default the mass is a body: its polar inertia m r_g^2 (calibrated) adds to the bottom twist
    dJ = truth.build_mdk(params, mass_at_bottom_centre=MASS_5_5_3)["M"] - M2
    assert dJ[8, 8] == pytest.approx(truth.added_mass_inertia(MASS_5_5_3, None, params), rel=1e-12)
    assert np.count_nonzero(np.abs(dJ) > 1e-15) == 1


def test_sensor_condition_ii_and_layout(params):
    """4.4.1 (ii): each accelerometer axis is perpendicular to its radius."""
    r_in = SIDE_3_4 / (2 * np.sqrt(3))
    plats = []
    for s in params["sensors"]:
        p = np.array(s["position"])
        n = np.array(s["direction"])
        assert abs(np.dot(p, n)) < 1e-12 * np.linalg.norm(p)
        assert np.linalg.norm(p) == pytest.approx(r_in)       # half way between longerons
        assert np.linalg.norm(n) == pytest.approx(1.0)
        plats.append(s["platform"])
    assert plats == [2, 2, 2, 3, 3, 3]
    # sin(theta_i - phi_i) = +1: the torsion influence is +r_in for every sensor
    C = truth.build_mdk(params)["C_acc"]
    assert np.allclose(C[:3, 5], r_in) and np.allclose(C[3:, 8], r_in)
    # proof masses colocated with accelerometers 4-6 (Fig. 7.6)
    B_pm = truth.build_mdk(params)["B_pm"]
    assert np.allclose(B_pm.T, C[3:])


def test_quadratic_radial_term_vanishes(params):
    """Eq. 4.7's r phi_dot^2 cos(theta - phi) term is zero with condition (ii)."""
    for s in params["sensors"]:
        p = np.array(s["position"])
        n = np.array(s["direction"])
        phi = np.arctan2(p[1], p[0])
        th = np.arctan2(n[1], n[0])
        assert abs(np.cos(th - phi)) < 1e-12
        assert np.sin(th - phi) == pytest.approx(1.0)


def test_first_pair_distinct_shapes(params):
    mp = truth.modal_properties(params)
    Phi = mp["Phi"]
    p1, p2 = Phi[:, 0], Phi[:, 1]
    mac = abs(p1 @ p2) ** 2 / ((p1 @ p1) * (p2 @ p2))
    assert mac < 0.05
    # bottom-centre participations point in clearly different directions
    b = mp["bottom_centre"][:2, :2]
    cosang = abs(b[:, 0] @ b[:, 1]) / (np.linalg.norm(b[:, 0]) * np.linalg.norm(b[:, 1]))
    assert cosang < 0.3
    # the two FRF contributions are not proportional: the 6x6 residue matrices
    # of modes 1 and 2 at the accelerometers / voice coils differ in rank-1 direction
    c1, c2 = mp["accelerometers"][:, 0], mp["accelerometers"][:, 1]
    assert abs(c1 @ c2) / (np.linalg.norm(c1) * np.linalg.norm(c2)) < 0.3


def test_frf_against_modal_formula(params, sys_nom):
    """StateSpace FRF (voice coils) equals the mass-normalised modal sum."""
    mp = truth.modal_properties(params)
    w = np.array([3.0, 5.58, 12.0, 24.8, 60.0])
    Hs = np.stack([sys_nom(1j * wk) for wk in w])[:, :, :3]
    Cphi, phiB = mp["accelerometers"], mp["voice_coils"]
    wn, z = mp["omega"], mp["zeta"]
    Hm = np.zeros_like(Hs)
    for k, wk in enumerate(w):
        s = 1j * wk
        g = s ** 2 / (s ** 2 + 2 * z * wn * s + wn ** 2)
        Hm[k] = Cphi @ np.diag(g) @ phiB
    assert np.allclose(Hs, Hm, rtol=1e-9, atol=1e-12 * np.max(np.abs(Hm)))


def test_proof_mass_loop_roll_up_and_pole(params):
    pl = params["proof_mass_loop"]
    p1, p2, mp_ = pl["p1"], pl["p2"], pl["moving_mass"]
    assert 24.88 < p1 < 39.99                 # between modes 8 and 9 (3.5.2)
    loop = truth.proof_mass_loop(params)
    for w in (0.5, 5.0, 30.0, 300.0):
        s = 1j * w
        expect = mp_ * (-w ** 2) * p1 * p2 / ((s + p1) * (s + p2))     # eq. 3.14 / 5.2
        assert loop(s)[0, 0] == pytest.approx(expect, rel=1e-10)
        assert abs(loop(s)[0, 1]) < 1e-14
    # two-zero roll-up: force/command ~ w^2 at low frequency
    r = abs(loop(1j * 0.2)[1, 1]) / abs(loop(1j * 0.1)[1, 1])
    assert r == pytest.approx(4.0, rel=1e-3)
    # the truth's proof-mass channel = force channel times the loop
    sd = truth.cfs_truth(params)
    sf = truth.cfs_truth(params, proof_mass_input="force")
    s = 1j * 7.3
    assert np.allclose(sd(s)[:, 3:], sf(s)[:, 3:] @ loop(s), rtol=1e-10)
    assert np.allclose(sd(s)[:, :3], sf(s)[:, :3], rtol=1e-12)


def test_ports_and_mass_addition_by_feedback(params):
    """Adding m at the bottom centre = closing F = -m a around the ports."""
    m = MASS_5_5_3
    P = truth.cfs_truth(params, extra_ports=True)
    assert list(P.input_labels[-3:]) == list(truth.PORT_INPUT_NAMES)
    assert list(P.output_labels[-3:]) == list(truth.PORT_OUTPUT_NAMES)
    # a pure mass (no weight in the bay tensions) is exactly the port feedback
    direct = truth.cfs_truth(params, mass_at_bottom_centre=m, inertia_at_bottom_centre=0.0, extra_ports=True,
                             gravity_stiffening=False)
    for w in (2.0, 5.2, 14.0, 40.0):
        s = 1j * w
        G = P(s)
        G11, G12, G21, G22 = G[:6, :6], G[:6, 6:], G[6:, :6], G[6:, 6:]
        Z = np.diag([m, m, 0.0])
        # u_p = -Z a_p, a_p = G21 u + G22 u_p  ->  a = G11 u + G12 u_p
        Hlft = G11 - G12 @ Z @ np.linalg.solve(np.eye(3) + G22 @ Z, G21)
        assert np.allclose(Hlft, direct(s)[:6, :6], rtol=1e-8, atol=1e-10)
    # modified frequencies drop for the bending modes and keep torsion (a point mass)
    mm = truth.modal_properties(params, mass_at_bottom_centre=m, inertia_at_bottom_centre=0.0,
                                gravity_stiffening=False)
    w0 = np.array([v[0] for v in TABLE_3_3.values()])
    assert np.all(mm["omega"][[0, 1]] < 0.95 * w0[[0, 1]])
    assert np.allclose(mm["omega"][[2, 5, 8]], w0[[2, 5, 8]], rtol=2e-3)


def test_port_participation_reproduces_port_frf(params):
    mp = truth.modal_properties(params)
    P = truth.cfs_truth(params, extra_ports=True)
    phi = mp["bottom_centre"]
    s = 1j * 9.0
    g = s ** 2 / (s ** 2 + 2 * mp["zeta"] * mp["omega"] * s + mp["omega"] ** 2)
    assert np.allclose(P(s)[6:, 6:], phi @ np.diag(g) @ phi.T, rtol=1e-9)


def test_antialias_option(params):
    s0 = truth.cfs_truth(params)
    s1 = truth.cfs_truth(params, antialias=True)
    assert s1.nstates == s0.nstates + 24
    w = 2 * np.pi * 100.0
    ratio = abs(s1(1j * w)[0, 0] / s0(1j * w)[0, 0])
    assert ratio == pytest.approx(1 / np.sqrt(2), rel=1e-6)     # -3 dB at the cutoff
    r1 = s1(1j * 1.0)[0, 0] / s0(1j * 1.0)[0, 0]
    assert abs(abs(r1) - 1) < 1e-6                        # flat pass band
    # phase lag of a 4-pole Butterworth at low frequency: 2.6131 w / wc
    assert -np.angle(r1) == pytest.approx(2.6131259 * 1.0 / w, rel=1e-4)


def test_bad_inputs(params):
    with pytest.raises(ValueError, match="mass_at_bottom_centre"):
        truth.cfs_truth(params, mass_at_bottom_centre=-1.0)
    with pytest.raises(ValueError, match="mass_at_bottom_centre"):
        truth.build_mdk(params, mass_at_bottom_centre=np.nan)
    with pytest.raises(ValueError, match="proof_mass_input"):
        truth.cfs_truth(params, proof_mass_input="voltage")
    with pytest.raises(ValueError, match="stiffness is not set"):
        truth.build_mdk(truth.default_parameters())
    with pytest.raises(TypeError, match="parameter dict"):
        truth.build_mdk([1, 2, 3])
    with pytest.raises(ValueError, match="does not exist"):
        truth.load_parameters("/nonexistent/cfs_truth.json")
    bad = truth.default_parameters()
    bad["modal_targets"]["frequencies"] = list(bad["modal_targets"]["frequencies"])[::-1]
    with pytest.raises(ValueError, match="strictly increasing"):
        truth.tune_parameters(bad)


# --- regeneration of the committed data files --------------------------------
def _load_make_data():
    spec = importlib.util.spec_from_file_location("make_data", ROOT / "tools" / "make_data.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _flatten(obj, prefix=""):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _flatten(v, f"{prefix}/{k}")
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _flatten(v, f"{prefix}[{i}]")
    else:
        yield prefix, obj


def test_regeneration_reproduces_committed_files(tmp_path):
    from cfs_support.uff import read_frf_uff
    md = _load_make_data()
    md.main(["--outdir", str(tmp_path)])
    with open(ROOT / "data" / "cfs_truth.json") as fh:
        old = dict(_flatten(json.load(fh)))
    with open(tmp_path / "cfs_truth.json") as fh:
        new = dict(_flatten(json.load(fh)))
    assert old.keys() == new.keys()
    for k in old:
        if isinstance(old[k], float):
            assert new[k] == pytest.approx(old[k], rel=1e-9, abs=1e-12), k
        else:
            assert new[k] == old[k], k
    total = 0
    for name in ("cfs_frf_full.uff", "cfs_frf_massmod_0953.uff"):
        w0, H0, i0, o0 = read_frf_uff(ROOT / "data" / name)
        w1, H1, i1, o1 = read_frf_uff(tmp_path / name)
        assert (i0, o0) == (i1, o1) == (list(truth.INPUT_NAMES), list(truth.OUTPUT_NAMES))
        assert H0.shape == (811, 6, 6)
        assert np.allclose(w0, w1, rtol=1e-12, atol=0)
        assert np.max(np.abs(H1 - H0)) <= 1e-9 * np.max(np.abs(H0))
        total += (ROOT / "data" / name).stat().st_size
    assert total < 10e6


def test_committed_massmod_file_shows_the_mass(params):
    """The mass-modified data set peaks lower than the nominal one near mode 1."""
    from cfs_support.uff import read_frf_uff
    w, H0, _, _ = read_frf_uff(ROOT / "data" / "cfs_frf_full.uff")
    _, H1, _, _ = read_frf_uff(ROOT / "data" / "cfs_frf_massmod_0953.uff")
    band = (w > 3.5) & (w < 7.0)
    rms0 = np.sqrt(np.sum(np.abs(H0[band, :, :3]) ** 2, axis=(1, 2)))
    rms1 = np.sqrt(np.sum(np.abs(H1[band, :, :3]) ** 2, axis=(1, 2)))
    w_pk0, w_pk1 = w[band][np.argmax(rms0)], w[band][np.argmax(rms1)]
    mm = truth.modal_properties(params, mass_at_bottom_centre=MASS_5_5_3)
    assert w_pk0 == pytest.approx(5.58, abs=0.2)
    assert w_pk1 == pytest.approx(mm["omega"][0], abs=0.2)


# --- bolting a secondary structure on (5.5-5.6) -------------------------------
def _str2_like():
    """A Str2-like secondary structure: interface body (x, y, theta) + a
    second mass hanging on flexible strips in x (about 12 rad/s, 5.5.1)."""
    m1, m2, J1, k = 0.6, 0.614, 2e-4, 0.614 * 12.0 ** 2
    M2 = np.diag([m1, m1, J1, m2])
    K2 = np.zeros((4, 4))
    K2[np.ix_([0, 3], [0, 3])] = k * np.array([[1, -1], [-1, 1]])
    D2 = 0.002 * K2
    T2 = np.hstack([np.eye(3), np.zeros((3, 1))])
    return M2, D2, K2, T2


def test_bolted_rigid_body_equals_added_mass(params):
    m, J = 0.953, 3e-4
    M2 = np.diag([m, m, J])
    Z = np.zeros((3, 3))
    sb = truth.cfs_truth_with_structure(M2, Z, Z, np.eye(3), params=params)
    sm = truth.cfs_truth(params, mass_at_bottom_centre=m, inertia_at_bottom_centre=J)
    for w in (3.0, 5.2, 11.0, 30.0):
        assert np.allclose(sb(1j * w), sm(1j * w), rtol=1e-8, atol=1e-10)


def test_bolted_structure_equals_port_impedance_feedback(params):
    """Constraint elimination agrees with closing the bottom-centre ports
    through the secondary structure's interface apparent mass."""
    M2, D2, K2, T2 = _str2_like()
    C2 = np.array([[0.0, 0.0, 0.0, 1.0]])            # accelerometer on the lower mass
    sb = truth.cfs_truth_with_structure(M2, D2, K2, T2, C2=C2, params=params,
                                        output_names2=["s2acc"], gravity_stiffening=False)
    assert sb.output_labels[-1] == "s2acc"
    P = truth.cfs_truth(params, extra_ports=True)
    i, o = [0, 1, 2], [3]
    for w in (2.0, 4.7, 11.0, 14.2, 25.0):
        s = 1j * w
        Zd = s ** 2 * M2 + s * D2 + K2                # dynamic stiffness
        S = Zd[np.ix_(i, i)] - Zd[np.ix_(i, o)] @ np.linalg.solve(Zd[np.ix_(o, o)], Zd[np.ix_(o, i)])
        Zm = S / s ** 2                               # apparent mass: F = -Zm a at the port
        G = P(s)
        G11, G12, G21, G22 = G[:6, :6], G[:6, 6:], G[6:, :6], G[6:, 6:]
        X = np.linalg.solve(np.eye(3) + G22 @ Zm, G21)
        H = G11 - G12 @ Zm @ X
        assert np.allclose(sb(s)[:6, :6], H, rtol=1e-7, atol=1e-9 * np.max(np.abs(H)))
        # the secondary accelerometer: q2 = -Zd_oo^-1 Zd_oi q_i
        a_port = X                                    # port accelerations per unit input
        a2 = -np.linalg.solve(Zd[np.ix_(o, o)], Zd[np.ix_(o, i)]) @ a_port
        assert np.allclose(sb(s)[6:, :6], a2, rtol=1e-7, atol=1e-9 * np.max(np.abs(a2)))


def test_gravity_stiffening_option(params):
    m = MASS_5_5_3
    pure = truth.modal_properties(params, mass_at_bottom_centre=m, gravity_stiffening=False)["omega"]
    grav = truth.modal_properties(params, mass_at_bottom_centre=m, gravity_stiffening=True)["omega"]
    assert np.array_equal(grav, truth.modal_properties(params, mass_at_bottom_centre=m)["omega"])  # default
    bend = [0, 1, 3, 4, 6, 7]
    assert np.all(grav[bend] > pure[bend])
    assert np.all(grav[bend] < 1.05 * pure[bend])
    K0 = truth.cfs_truth_matrices(params)[2]
    K1 = truth.cfs_truth_matrices(params, mass_at_bottom_centre=m, gravity_stiffening=True)[2]
    g, L = params["gravity"], params["geometry"]["bay_height"]
    assert (K1 - K0)[0, 0] == pytest.approx(2 * m * g / L)    # bays 1 and 2 meet at platform 1


def test_bolted_bad_inputs(params):
    M2, D2, K2, T2 = _str2_like()
    with pytest.raises(ValueError, match="constrain"):
        truth.bolted_assembly(M2, D2, K2, T2, params, constrain=("z",))
    with pytest.raises(ValueError, match="interface has 2 rows"):
        truth.bolted_assembly(M2, D2, K2, T2[:2], params)
    with pytest.raises(ValueError, match="symmetric"):
        bad = K2.copy()
        bad[0, 3] += 1.0
        truth.bolted_assembly(M2, D2, bad, T2, params)
    with pytest.raises(ValueError, match="positive definite"):
        truth.bolted_assembly(np.diag([1.0, 1.0, 0.0, 1.0]), D2, K2, T2, params)
    with pytest.raises(ValueError, match="B2 has 3 rows"):
        truth.cfs_truth_with_structure(M2, D2, K2, T2, B2=np.ones((3, 1)), params=params)


# --- the subpackage's public face ---------------------------------------------
def test_subpackage_reexports_the_cfs_truth():
    """``cfs_support.truth`` re-exports exactly the public names of ``truth.cfs``."""
    from cfs_support.truth import cfs
    assert sorted(truth.__all__) == sorted(cfs.__all__)
    for name in cfs.__all__:
        assert getattr(truth, name) is getattr(cfs, name), name
    assert all(not n.startswith("_") for n in cfs.__all__)


def test_parameters_or_default_caches_the_committed_file(params):
    a = truth.parameters_or_default()
    assert a is truth.parameters_or_default(None)        # loaded once
    assert a == params
    own = {"x": 1}
    assert truth.parameters_or_default(own) is own
    with pytest.raises(TypeError, match="truth parameter dict"):
        truth.parameters_or_default("cfs_truth.json")


def test_butterworth_bank_is_the_antialias_filter():
    """Unit DC gain, -3 dB at the cut-off, block diagonal over the channels."""
    import control
    A, B, C, D = truth.butterworth_bank(2, cutoff_hz=100.0, order=4)
    assert A.shape == (8, 8) and B.shape == (8, 2) and C.shape == (2, 8)
    f = control.ss(A, B, C, D)
    assert np.allclose(f(0.0), np.eye(2), atol=1e-9)
    g = f(1j * 2 * np.pi * 100.0)
    assert abs(g[0, 0]) == pytest.approx(1 / np.sqrt(2), rel=1e-9) and abs(g[0, 1]) < 1e-12


# --- gravity (geometric) stiffness of the hanging truss -----------------------------
def _hanging_chain(params, masses, inertia_ratio=2.0):
    """The truth's parameters with no elastic stiffness and point-like platforms:
    what is left is the hanging chain (each bay a pendulum link of length L)."""
    import copy
    p = copy.deepcopy(params)
    R = p["geometry"]["longeron_radius"]
    p["components"] = [{"name": f"m{k + 1}", "platform": k + 1, "mass": float(m), "position": [0.0, 0.0],
                        "inertia": float(inertia_ratio * m * R ** 2), "note": "test"}
                       for k, m in enumerate(masses)]
    for b in p["bays"]:
        b["k_u"] = b["k_v"] = b["k_theta"] = 0.0
    return p


def test_gravity_stiffness_is_the_hanging_chain(params):
    """Three equal masses on three equal links: omega^2 = (g/L) x_k with x_k the zeros of
    the Laguerre polynomial L_3 (-x^3 + 9x^2 - 18x + 6 = 0), the classical triple pendulum;
    the twist of each bay (three longerons at radius R carrying T/3 each, a trifilar
    suspension) gives the same chain with T R^2/L on the polar inertia."""
    p = _hanging_chain(params, [1.0, 1.0, 1.0], inertia_ratio=2.0)
    g, L = p["gravity"], p["geometry"]["bay_height"]
    x = np.sort(np.roots([-1.0, 9.0, -18.0, 6.0]).real)
    lateral = np.sqrt(g / L * x)
    torsion = np.sqrt(g / L * x / 2.0)          # J = 2 m R^2
    want = np.sort(np.concatenate([lateral, lateral, torsion]))
    got = truth.modal_properties(p)["undamped_omega"]
    assert np.allclose(got, want, rtol=1e-12)


def test_gravity_stiffening_heavy_bottom_mass_is_a_pendulum(params):
    """A mass M >> the chain's at the bottom: with its weight in the tensions the lowest
    mode tends to the simple pendulum of the whole height, sqrt(g / H), whatever M; as a
    pure mass (no weight) it tends to zero like 1/sqrt(M)."""
    p = _hanging_chain(params, [1.0, 1.0, 1.0])
    g, H = p["gravity"], p["geometry"]["height"]
    w_pend = np.sqrt(g / H)
    for M in (1e3, 1e4):
        grav = truth.modal_properties(p, mass_at_bottom_centre=M, gravity_stiffening=True)["undamped_omega"][0]
        pure = truth.modal_properties(p, mass_at_bottom_centre=M, gravity_stiffening=False)["undamped_omega"][0]
        # first-order correction of the chain's own masses: O(m / M)
        assert grav == pytest.approx(w_pend, rel=10.0 / M)
        assert pure < 5 * w_pend / np.sqrt(M)


def test_gravity_stiffening_on_table_5_5(params):
    """What the added mass's weight does to Table 5.5's mass-modified frequencies (0.953 kg).

    A pure mass lowers or keeps every mode; with its weight in the bay tensions the
    first pair falls less and the torsion modes (3, 6, 9; a point mass adds no polar
    inertia) rise.  The measured values are in the calibration report; here only the
    physics is asserted."""
    m = MASS_5_5_3
    w0 = truth.modal_properties(params)["undamped_omega"]
    pure = truth.modal_properties(params, mass_at_bottom_centre=m, gravity_stiffening=False)["undamped_omega"] / w0
    grav = truth.modal_properties(params, mass_at_bottom_centre=m, gravity_stiffening=True)["undamped_omega"] / w0
    assert np.all(pure <= 1 + 1e-12)
    assert np.all(grav > pure)
    assert set(np.flatnonzero(grav > 1)) == {2, 5, 8}
    assert 1 - grav[0] < 1 - pure[0]


# --- the hanging truss's gravity stiffness: limits and an independent computation (issue 14) ---
def _longeron_geometric_stiffness(params, extra=0.0):
    """Independent computation of the gravity (geometric) stiffness: each of the three
    longerons of bay b is a string of tension T_b/3 (T_b = weight below the bay) and
    length L between its two joints; its potential is (T_b/3) / (2L) |du_joint|^2 with
    du_joint the relative horizontal displacement of its end joints, and a joint at
    vertex r of a platform moves by (x - th r_y, y + th r_x).  Built joint by joint from
    the vertex coordinates (no use of the truth's T R^2 / L formula)."""
    g, L, a = params["gravity"], params["geometry"]["bay_height"], params["geometry"]["side"]
    R = a / np.sqrt(3.0)
    ang = np.deg2rad([210.0, 330.0, 90.0])
    V = R * np.column_stack([np.cos(ang), np.sin(ang)])
    plat = list(truth.mass_budget(params)["platform"])
    plat[2] += extra
    K = np.zeros((9, 9))
    for b in range(3):
        T = g * sum(plat[b:])
        for r in V:
            J = np.zeros((2, 9))                      # joint displacement of the lower end - upper end
            for sign, p in ((1.0, b), (-1.0, b - 1)):
                if p < 0:
                    continue                          # the ceiling does not move
                J[:, 3 * p: 3 * p + 3] += sign * np.array([[1.0, 0.0, -r[1]], [0.0, 1.0, r[0]]])
            K += (T / 3.0) / L * J.T @ J
    return K


def _no_gravity(params):
    import copy
    p = copy.deepcopy(params)
    p["gravity"] = 0.0
    return p


def test_gravity_stiffness_is_the_weight_below_each_bay(params):
    """K(g) - K(g = 0) is the longerons' string stiffness, nominal and with 0.953 kg added
    (its weight in every bay); exact assembly, so the agreement is to rounding of ||K||."""
    K0 = truth.cfs_truth_matrices(_no_gravity(params))[2]
    tol = 1e-12 * np.max(np.abs(truth.cfs_truth_matrices(params)[2]))
    for m in (0.0, MASS_5_5_3):
        K = truth.cfs_truth_matrices(params, mass_at_bottom_centre=m)[2]
        assert np.allclose(K - K0, _longeron_geometric_stiffness(params, m), rtol=0, atol=tol)
    # the pure mass keeps the nominal K
    Kp = truth.cfs_truth_matrices(params, mass_at_bottom_centre=MASS_5_5_3, gravity_stiffening=False)[2]
    assert np.array_equal(Kp, truth.cfs_truth_matrices(params)[2])


def test_zero_gravity_limit_is_the_elastic_model(params):
    """With g = 0 the stiffness is the elastic bay springs alone (assembled here from
    k_u, k_v, psi, k_theta by hand) and gravity stiffening changes nothing."""
    p = _no_gravity(params)
    K = np.zeros((9, 9))
    for b, bay in enumerate(p["bays"]):
        c, s = np.cos(np.radians(bay["psi_deg"])), np.sin(np.radians(bay["psi_deg"]))
        kb = np.zeros((3, 3))
        kb[:2, :2] = np.array([[c, -s], [s, c]]) @ np.diag([bay["k_u"], bay["k_v"]]) @ np.array([[c, s], [-s, c]])
        kb[2, 2] = bay["k_theta"]
        E = np.zeros((3, 9))
        E[:, 3 * b: 3 * b + 3] = np.eye(3)
        if b > 0:
            E[:, 3 * b - 3: 3 * b] = -np.eye(3)
        K += E.T @ kb @ E
    got = truth.cfs_truth_matrices(p, mass_at_bottom_centre=MASS_5_5_3)[2]
    assert np.allclose(got, K, rtol=0, atol=1e-12 * np.max(np.abs(K)))
    assert np.array_equal(got, truth.cfs_truth_matrices(p, mass_at_bottom_centre=MASS_5_5_3,
                                                        gravity_stiffening=False)[2])


def test_rigid_lower_bays_limit_is_one_body_on_bay_1(params):
    """Bays 2 and 3 made (nearly) rigid: the lower structure moves as one body of mass
    M_moving on bay 1, so the lowest lateral mode along a principal axis of bay 1 is
    omega^2 = (k_u1 + g M / L) / M; with m added and its weight in the tension,
    (k_u1 + g (M + m) / L) / (M + m).  The stiff bays perturb this by O(k_u1 / k_rigid)."""
    import copy
    p = copy.deepcopy(params)
    for c in p["components"]:                 # centred masses: no bending-torsion coupling
        c["position"] = [0.0, 0.0] if c["name"].startswith("cable") else c["position"]
    k_rigid = 1e9
    for b in p["bays"][1:]:
        b["k_u"] = b["k_v"] = b["k_theta"] = k_rigid
    p["bays"][0]["k_v"] = 2.0 * p["bays"][0]["k_u"]       # separate the two lateral modes
    g, L = p["gravity"], p["geometry"]["bay_height"]
    M = truth.mass_budget(p)["moving"]
    k1 = p["bays"][0]["k_u"]
    tol = 10 * (k1 + g * M / L) / k_rigid
    for m, grav in ((0.0, True), (MASS_5_5_3, True), (MASS_5_5_3, False)):
        w = truth.modal_properties(p, mass_at_bottom_centre=m, gravity_stiffening=grav)["undamped_omega"][0]
        want = np.sqrt((k1 + g * (M + (m if grav else 0.0)) / L) / (M + m))
        assert w == pytest.approx(want, rel=tol)


def test_gravity_stiffening_keeps_symmetry(params):
    """A symmetric truss (psi = 0, k_u = k_v, centred masses) has exactly degenerate bending
    pairs; the weight of a mass at the centre keeps them degenerate and K symmetric."""
    import copy
    p = copy.deepcopy(params)
    for c in p["components"]:
        if c["name"].startswith("cable"):
            c["position"] = [0.0, 0.0]
    for b in p["bays"]:
        b["psi_deg"] = 0.0
        b["k_v"] = b["k_u"]
    for m in (0.0, MASS_5_5_3):
        K = truth.cfs_truth_matrices(p, mass_at_bottom_centre=m)[2]
        assert np.array_equal(K, K.T)
        mp = truth.modal_properties(p, mass_at_bottom_centre=m)
        w, sh = mp["undamped_omega"], mp["shape"]
        bend = np.array([w[i] for i in range(9) if sh[i] == "bending"])
        # eigenvalues of a symmetric pencil: a double eigenvalue agrees to ~eps * cond
        assert np.allclose(bend[0::2], bend[1::2], rtol=1e-9)


def test_mass_budget_closes(params):
    """The cabling closes the 7.78 kg of 5.5.1 exactly, with non-negative masses; moving + fixed
    = total; the platform masses are the sums of their components."""
    mb = truth.mass_budget(params)
    assert mb["total"] == pytest.approx(TOTAL_MASS_5_5_1, rel=1e-12)
    assert mb["moving"] + mb["fixed"] == pytest.approx(mb["total"], rel=1e-14)
    assert sum(mb["platform"]) == pytest.approx(mb["moving"], rel=1e-14)
    assert all(c["mass"] >= 0 for c in params["components"])
    for p in (1, 2, 3):
        assert mb["platform"][p - 1] == pytest.approx(
            sum(c["mass"] for c in params["components"] if c["platform"] == p), rel=1e-14)


def test_bolted_hanging_mass(params):
    """A rigid body bolted on with its weight given explicitly equals the added mass with
    gravity stiffening; the default estimate is exact for a rigid body; bad values are refused."""
    m, J = MASS_5_5_3, 3e-4
    M2 = np.diag([m, m, J])
    Z = np.zeros((3, 3))
    sm = truth.cfs_truth(params, mass_at_bottom_centre=m, inertia_at_bottom_centre=J)
    for hm in (None, m):
        sb = truth.cfs_truth_with_structure(M2, Z, Z, np.eye(3), params=params, hanging_mass=hm)
        for w in (3.0, 5.2, 30.0):
            assert np.allclose(sb(1j * w), sm(1j * w), rtol=1e-8, atol=1e-10)
    a0 = truth.bolted_assembly(M2, Z, Z, np.eye(3), params, hanging_mass=0.0)
    a1 = truth.bolted_assembly(M2, Z, Z, np.eye(3), params, gravity_stiffening=False)
    assert np.allclose(a0["K"], a1["K"], rtol=0, atol=1e-12 * np.max(np.abs(a1["K"])))
    for bad in (-1.0, float("nan"), "1"):
        with pytest.raises(ValueError, match="hanging_mass"):
            truth.bolted_assembly(M2, Z, Z, np.eye(3), params, hanging_mass=bad)


def test_tune_warm_start_follows_the_branch(params):
    """Warm-started tuning from the committed stiffnesses returns them (same branch), and
    after a small mass change still meets Table 3.3 exactly; missing stiffnesses are refused."""
    import copy
    again = truth.tune_parameters(params, warm_start=True)
    for a, b in zip(again["bays"], params["bays"]):
        for k in ("k_u", "k_v", "k_theta"):
            assert a[k] == pytest.approx(b[k], rel=1e-8)
    p = copy.deepcopy(params)
    for c in p["components"]:
        if c["name"].startswith("proof_mass"):
            c["mass"] *= 1.02
    w = truth.modal_properties(truth.tune_parameters(p, warm_start=True))["undamped_omega"]
    assert np.allclose(w, [v[0] for v in TABLE_3_3.values()], rtol=1e-9)
    bad = copy.deepcopy(params)
    bad["bays"][0]["k_u"] = None
    with pytest.raises(ValueError, match="warm_start"):
        truth.tune_parameters(bad, warm_start=True)
