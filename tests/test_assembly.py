"""Tests for cfs_support.assembly (thesis Chapter 4, Sections 5.1-5.4)."""
import numpy as np
import pytest
import control
from hypothesis import given, settings, strategies as st

from cfs_support.assembly import (
    Port,
    add_damping,
    add_mass,
    add_mass_off_cg,
    add_stiffness,
    chain_mdk,
    connect,
    connect_lft,
    interface_system,
    join_mdk,
    mdk_statespace,
    modal_properties,
    modify,
    plate_cg_port,
    plate_on_beam,
    remove_dropped_modes,
    sdm_block,
    sdm_chain,
    series_sdm_lft,
)
from cfs_support.lft import frd, lft_lower

W = np.linspace(0.05, 3.0, 61)
HSET = settings(max_examples=15, deadline=None, derandomize=True)

STRUCT_I = dict(m=(1.0, 2.0), d=(0.001, 0.002), k=(1.0, 3.0))
STRUCT_II = dict(m=(5.0, 7.0), d=(0.002, 0.003), k=(4.0, 8.0))
ACC = ("acceleration",)


def sim(sys, T):
    """Realisation with new state z = T x: (T A T^-1, T B, C T^-1, D)."""
    A, B, C, D = (np.asarray(x) for x in (sys.A, sys.B, sys.C, sys.D))
    Ti = np.linalg.inv(T)
    return control.ss(T @ A @ Ti, T @ B, C @ Ti, D)


def printed(value, thesis, decimals):
    """|value - thesis| within half a unit of the last printed digit."""
    return abs(value - thesis) <= 0.5 * 10.0 ** (-decimals) * 1.01


def eig_sorted(sys):
    ev = np.linalg.eigvals(np.asarray(sys.A))
    return ev[np.lexsort((ev.imag, ev.real))]


def assert_same_eigs(s1, s2, tol=1e-10):
    e1 = np.sort_complex(np.round(np.linalg.eigvals(np.asarray(s1.A)), 12))
    e2 = np.sort_complex(np.round(np.linalg.eigvals(np.asarray(s2.A)), 12))
    assert e1.shape == e2.shape
    # pair by nearest neighbour (robust against ordering of conjugates)
    used = np.zeros(e2.size, bool)
    for lam in e1:
        d = np.abs(e2 - lam) + used * 1e300
        j = int(np.argmin(d))
        assert d[j] <= tol * max(1.0, abs(lam)), (lam, e2[j])
        used[j] = True


def assert_same_frf(s1, s2, rtol=1e-10):
    H1, H2 = frd(s1, W), frd(s2, W)
    assert H1.shape == H2.shape
    np.testing.assert_allclose(H1, H2, rtol=0, atol=rtol * max(1.0, np.abs(H2).max()))


# --- SDM models (Section 4.3) ----------------------------------------------
def test_sdm_block_is_fig_4_2():
    m, d, k = 2.0, 0.3, 5.0
    s = sdm_block(m, d, k)
    np.testing.assert_allclose(s.A, [[0, 1], [-k / m, -d / m]])
    np.testing.assert_allclose(s.B, [[0], [1 / m]])
    np.testing.assert_allclose(s.C, [[1, 0], [0, 1], [-k / m, -d / m]])
    np.testing.assert_allclose(s.D, [[0], [0], [1 / m]])


def test_chain_matrices_are_eq_4_2():
    M, D, K = chain_mdk((1.0, 2.0), (0.1, 0.2), (1.0, 3.0))
    np.testing.assert_allclose(M, np.diag([1.0, 2.0]))
    np.testing.assert_allclose(D, [[0.3, -0.2], [-0.2, 0.2]])
    np.testing.assert_allclose(K, [[4.0, -3.0], [-3.0, 3.0]])


def test_output_ordering_grouped_by_quantity():
    s = sdm_chain(**STRUCT_I)
    H = frd(s, W)
    jw = 1j * W[:, None, None]
    # rows: x1 x2 v1 v2 a1 a2
    np.testing.assert_allclose(H[:, 2:4], jw * H[:, 0:2], rtol=1e-10)
    np.testing.assert_allclose(H[:, 4:6], jw ** 2 * H[:, 0:2], rtol=1e-9)
    sa = sdm_chain(**STRUCT_I, outputs=("acceleration", "displacement"))
    np.testing.assert_allclose(frd(sa, W), H[:, [4, 5, 0, 1]], rtol=1e-12)


@pytest.mark.parametrize(
    "struct, omega, zeta",
    [(STRUCT_I, (0.5365, 2.2830), (2.553e-4, 8.160e-4)),
     (STRUCT_II, (0.5294, 1.8063), (1.266e-4, 3.584e-4))],
)
def test_table_5_1_modal_properties(struct, omega, zeta):
    w, z = modal_properties(sdm_chain(**struct))
    for wi, ti in zip(w, omega):
        assert printed(wi, ti, 4), (wi, ti)
    for zi, ti in zip(z, zeta):
        assert printed(zi * 1e4, ti * 1e4, 3), (zi, ti)


def test_modal_properties_known_values_and_real_eigs():
    wn, zt = 3.0, 0.05
    A = [[0, 1], [-wn ** 2, -2 * zt * wn]]
    w, z = modal_properties(A)
    np.testing.assert_allclose([w[0], z[0]], [wn, zt], rtol=1e-12)
    w, z = modal_properties(np.diag([-2.0, 0.0]), include_real=True)
    np.testing.assert_allclose(w, [0.0, 2.0])
    assert np.isnan(z[0]) and z[1] == 1.0
    assert modal_properties(np.diag([-2.0, 0.0]))[0].size == 0


chains = st.lists(st.tuples(st.floats(0.2, 5), st.floats(0.0, 0.05), st.floats(0.1, 10)),
                  min_size=1, max_size=4)


@HSET
@given(chains)
def test_series_lft_equals_direct_chain(blocks):
    m, d, k = (np.array(x) for x in zip(*blocks))
    direct = sdm_chain(m, d, k)
    lft = series_sdm_lft(blocks)
    assert_same_frf(lft, direct)
    assert_same_eigs(lft, direct, 1e-9)


def test_series_lft_with_identified_style_blocks():
    """StateSpace blocks in another realisation plus explicit couplings."""
    rng = np.random.default_rng(5)
    blocks = []
    for m, d, k in zip(STRUCT_I["m"], STRUCT_I["d"], STRUCT_I["k"]):
        b = sdm_block(m, d, k)
        S = rng.standard_normal((2, 2)) + 2 * np.eye(2)
        blocks.append(sim(b, S))
    lft = series_sdm_lft(blocks, couplings=[(STRUCT_I["k"][1], STRUCT_I["d"][1])], outputs=ACC)
    assert_same_frf(lft, sdm_chain(**STRUCT_I, outputs=ACC))


# --- modification (Figs. 4.6-4.7, Tables 5.2) -------------------------------
TABLE_5_2 = {  # thesis printed values (Theo. = LFT in the thesis)
    "I": dict(omega=(0.5084, 2.2436), zeta=(2.411e-4, 8.068e-4)),
    "II": dict(omega=(0.5215, 1.7995), zeta=(1.245e-4, 3.567e-4)),
}


@pytest.mark.parametrize("name, struct", [("I", STRUCT_I), ("II", STRUCT_II)])
def test_table_5_2_mass_added_at_m2(name, struct):
    P = sdm_chain(**struct)
    n = 2
    # port of mass 2: force input 1, acceleration output 2n + 1
    mod = add_mass(P, 0.3, Port((1,), (2 * n + 1,)))
    m2 = (struct["m"][0], struct["m"][1] + 0.3)
    theo = sdm_chain(m2, struct["d"], struct["k"])
    assert_same_frf(mod, theo)
    assert_same_eigs(mod, theo)
    w, z = modal_properties(mod)
    wt, zt = modal_properties(theo)
    np.testing.assert_allclose(w, wt, rtol=1e-10)
    np.testing.assert_allclose(z, zt, rtol=1e-8)
    t = TABLE_5_2[name]
    assert printed(w[0], t["omega"][0], 4)
    for zi, ti in zip(z, t["zeta"]):
        assert printed(zi * 1e4, ti * 1e4, 3)


@pytest.mark.parametrize("name, struct, exact", [("I", STRUCT_I, 2.2463), ("II", STRUCT_II, 1.7955)])
def test_table_5_2_second_frequency_is_misprinted(name, struct, exact):
    """The printed omega_2 of Table 5.2 (2.2436, 1.7995) is a digit transposition/typo.

    Both the direct M, D, K model and the LFT give 2.2463 and 1.7955; the
    printed damping ratios and omega_1 agree with these models, and no other
    placement of the 0.3 mass reproduces the printed omega_2.
    """
    m2 = (struct["m"][0], struct["m"][1] + 0.3)
    w, _ = modal_properties(sdm_chain(m2, struct["d"], struct["k"]))
    assert printed(w[1], exact, 4)
    assert not printed(w[1], TABLE_5_2[name]["omega"][1], 4)
    m1 = (struct["m"][0] + 0.3, struct["m"][1])
    w1, _ = modal_properties(sdm_chain(m1, struct["d"], struct["k"]))
    assert not printed(w1[1], TABLE_5_2[name]["omega"][1], 3)


def modal_form(sys):
    """Real block-modal (block-diagonal A) realisation, by eigenvectors."""
    A = np.asarray(sys.A)
    lam, V = np.linalg.eig(A)
    cols, seen = [], np.zeros(lam.size, bool)
    for i in np.argsort(lam.imag):
        if seen[i] or lam[i].imag < 0:
            continue
        seen[i] = True
        cols += [V[:, i].real, V[:, i].imag]
    S = np.column_stack(cols)
    return sim(sys, np.linalg.inv(S))


def test_realisation_invariance_of_mass_addition():
    P = sdm_chain(**STRUCT_II)
    port = Port((1,), (5,))
    ref = add_mass(P, 0.3, port)
    Pm = modal_form(P)
    Am = np.asarray(Pm.A)
    assert np.allclose(Am[0, 2:], 0) and np.allclose(Am[2:, 0], 0)   # block modal
    rng = np.random.default_rng(11)
    S = rng.standard_normal((4, 4)) + 3 * np.eye(4)
    Pr = sim(P, S)
    for alt in (Pm, Pr):
        mod = add_mass(alt, 0.3, port)
        assert_same_frf(mod, ref, 1e-9)
        assert_same_eigs(mod, ref, 1e-9)


def test_add_stiffness_and_damping_vs_direct():
    m, d, k = STRUCT_I["m"], STRUCT_I["d"], STRUCT_I["k"]
    P = sdm_chain(m, d, k)
    # rows: x1 x2 v1 v2 a1 a2 -> spring to ground at mass 2 (displacement output 1)
    ks = add_stiffness(P, 0.7, Port((1,), (1,)))
    M, D, K = chain_mdk(m, d, k)
    K2 = K.copy()
    K2[1, 1] += 0.7
    assert_same_frf(ks, mdk_statespace(M, D, K2))
    ds = add_damping(P, 0.05, Port((1,), (3,)))
    D2 = D.copy()
    D2[1, 1] += 0.05
    assert_same_frf(ds, mdk_statespace(M, D2, K))
    # spring between masses 1 and 2 via a two-point port and k [[1,-1],[-1,1]]
    kk = 0.4 * np.array([[1.0, -1.0], [-1.0, 1.0]])
    kb = add_stiffness(P, kk, Port((0, 1), (0, 1)))
    assert_same_frf(kb, mdk_statespace(M, D, K + kk))


def test_mimo_mass_matrix_and_frd_modification():
    rng = np.random.default_rng(2)
    n = 3
    X = rng.standard_normal((n, n))
    M = X @ X.T + n * np.eye(n)
    Y = rng.standard_normal((n, n))
    K = Y @ Y.T + np.eye(n)
    D = 0.01 * K
    P = mdk_statespace(M, D, K, outputs=ACC)
    dM = np.array([[0.5, 0.1], [0.1, 0.3]])
    port = Port((0, 2), (0, 2))
    mod = add_mass(P, dM, port)
    M2 = M.copy()
    M2[np.ix_([0, 2], [0, 2])] += dM
    assert_same_frf(mod, mdk_statespace(M2, D, K, outputs=ACC))
    # the same on FRD data (Fig. 5.1)
    np.testing.assert_allclose(add_mass(frd(P, W), dM, port), frd(mod, W), rtol=1e-9, atol=1e-12)


def test_modification_errors():
    P = sdm_chain(**STRUCT_I)
    with pytest.raises(ValueError, match="mass must be > 0"):
        add_mass(P, 0.0, Port((1,), (5,)))
    with pytest.raises(ValueError, match="mass must be > 0"):
        add_mass(P, -0.3, Port((1,), (5,)))
    with pytest.raises(ValueError, match="positive definite"):
        add_mass(P, -np.eye(2), Port((0, 1), (4, 5)))
    with pytest.raises(ValueError, match="stiffness must be > 0"):
        add_stiffness(P, -1.0, Port((1,), (1,)))
    with pytest.raises(ValueError, match="out of range"):
        add_mass(P, 0.3, Port((2,), (5,)))
    with pytest.raises(ValueError, match="1 input channels but 2 output channels"):
        add_mass(P, 0.3, Port((1,), (4, 5)))
    with pytest.raises(ValueError, match="repeats a channel"):
        add_mass(P, 0.3, Port((1, 1), (4, 5)))
    with pytest.raises(ValueError, match="Port"):
        add_mass(P, 0.3, 5)
    with pytest.raises(ValueError, match="every mass must be > 0"):
        sdm_chain((1.0, 0.0), (0.1, 0.1), (1.0, 1.0))
    with pytest.raises(ValueError, match="equal length"):
        sdm_chain((1.0, 2.0), (0.1,), (1.0, 1.0))
    with pytest.raises(ValueError, match="unknown output quantity 'jerk'"):
        sdm_chain(**STRUCT_I, outputs=("jerk",))
    with pytest.raises(ValueError, match="not positive definite"):
        mdk_statespace(np.diag([1.0, -1.0]), np.eye(2), np.eye(2))
    with pytest.raises(ValueError, match="couplings must be given"):
        series_sdm_lft([sdm_block(1, 0, 1), sdm_block(1, 0, 1)])
    with pytest.raises(ValueError, match="3 outputs"):
        series_sdm_lft([sdm_block(1, 0, 1, outputs=ACC)], couplings=[])


# --- plate on a beam (Section 4.4.1-4.4.2) ----------------------------------
PLATE = dict(mass=2.0, inertia=0.5, stiffness=(3.0, 4.0, 1.5), damping=(0.01, 0.02, 0.005))
SENSORS = [(0.3, 0.2, 0.2 + np.pi / 2), (0.5, 1.0, 1.0 - np.pi / 2), (0.0, 0.0, 0.7)]
ACTUATORS = [(0.4, 0.3, 1.2), (0.2, 2.0, 0.1)]


def eq_4_10(w, S, Aj, p=PLATE):
    s = 1j * w
    M, Ir = p["mass"], p["inertia"]
    (Kx, Ky, Kr), (Dx, Dy, Dr) = p["stiffness"], p["damping"]
    H = np.zeros((w.size, len(S), len(Aj)), complex)
    for i, (ri, phi_i, th_i) in enumerate(S):
        for j, (rj, phi_j, th_j) in enumerate(Aj):
            H[:, i, j] = (np.cos(th_i) * s ** 2 / (M * s ** 2 + Dx * s + Kx) * np.cos(th_j)
                          + np.sin(th_i) * s ** 2 / (M * s ** 2 + Dy * s + Ky) * np.sin(th_j)
                          + ri * np.sin(th_i - phi_i) * s ** 2 / (Ir * s ** 2 + Dr * s + Kr)
                          * rj * np.sin(th_j - phi_j))
    return H


def test_plate_matches_eq_4_10_and_feedthrough():
    P = plate_on_beam(**PLATE, sensors=SENSORS, actuators=ACTUATORS)
    np.testing.assert_allclose(frd(P, W), eq_4_10(W, SENSORS, ACTUATORS), rtol=1e-10, atol=1e-12)
    Dexp = np.array([[np.cos(ti) * np.cos(tj) / 2.0 + np.sin(ti) * np.sin(tj) / 2.0
                      + ri * np.sin(ti - pi) * rj * np.sin(tj - pj) / 0.5
                      for rj, pj, tj in ACTUATORS] for ri, pi, ti in SENSORS])
    np.testing.assert_allclose(P.D, Dexp, rtol=1e-12)
    w, _ = modal_properties(P)
    np.testing.assert_allclose(w, np.sort(np.sqrt([3.0 / 2, 4.0 / 2, 1.5 / 0.5])), rtol=1e-4)


def test_plate_condition_ii_violation_names_sensor():
    bad = SENSORS[:1] + [(0.5, 1.0, 1.3)]
    with pytest.raises(ValueError, match=r"sensor 1 violates condition \(ii\).*radial acceleration"):
        plate_on_beam(**PLATE, sensors=bad, actuators=ACTUATORS)
    with pytest.raises(ValueError, match=r"\(r, phi, theta\) triples"):
        plate_on_beam(**PLATE, sensors=[(1.0, 2.0)], actuators=ACTUATORS)
    with pytest.raises(ValueError, match="mass and inertia must be finite and > 0"):
        plate_on_beam(**{**PLATE, "inertia": 0.0}, sensors=SENSORS, actuators=ACTUATORS)


def test_mass_off_cg_thesis_form_and_exact_point_mass():
    P = plate_on_beam(**PLATE, sensors=SENSORS, actuators=ACTUATORS, cg_channels=True)
    port = plate_cg_port(len(SENSORS), len(ACTUATORS))
    m2, rb, psi = 0.4, 0.6, 0.8
    # thesis eq. 4.11: adds m2 to both translations and m2 r^2 to the inertia
    mod = add_mass_off_cg(P, m2, rb, port)
    C0 = np.vstack([np.column_stack([np.cos([s[2] for s in SENSORS]), np.sin([s[2] for s in SENSORS]),
                                     [s[0] * np.sin(s[2] - s[1]) for s in SENSORS]]), np.eye(3)])
    B0 = np.hstack([np.vstack([np.cos([a[2] for a in ACTUATORS]), np.sin([a[2] for a in ACTUATORS]),
                               [a[0] * np.sin(a[2] - a[1]) for a in ACTUATORS]]), np.eye(3)])
    Dm, Km = np.diag(PLATE["damping"]), np.diag(PLATE["stiffness"])
    Mt = np.diag([2.0 + m2, 2.0 + m2, 0.5 + m2 * rb ** 2])
    assert_same_frf(mod, mdk_statespace(Mt, Dm, Km, B0, C0, outputs=ACC))
    # exact rigid point mass at (r, psi): coupled mass matrix
    modx = add_mass_off_cg(P, m2, rb, port, psi=psi)
    T = np.array([[1, 0, -rb * np.sin(psi)], [0, 1, rb * np.cos(psi)]])
    Mx = np.diag([2.0, 2.0, 0.5]) + m2 * T.T @ T
    assert_same_frf(modx, mdk_statespace(Mx, Dm, Km, B0, C0, outputs=ACC))
    with pytest.raises(ValueError, match="r_bar must be a finite distance >= 0"):
        add_mass_off_cg(P, m2, -1.0, port)
    with pytest.raises(ValueError, match="3 c.g. channels"):
        add_mass_off_cg(P, m2, rb, Port((0, 1), (0, 1)))
    with pytest.raises(ValueError, match="mass must be > 0"):
        add_mass_off_cg(P, 0.0, rb, port)


# --- connection (Figs. 4.11-4.13, eq. 4.12, Table 5.4) ----------------------
def two_structures():
    P = sdm_chain(**STRUCT_I, outputs=ACC)
    K = sdm_chain(**STRUCT_II, outputs=ACC)
    return P, K


def joined_exact():
    M, D, K, _ = join_mdk(*chain_mdk(**STRUCT_I), *chain_mdk(**STRUCT_II), [1], [1])
    # joined DOFs: (x1_I, joint, x1_II)
    return mdk_statespace(M, D, K, outputs=ACC)


def test_table_5_4_exact_and_connected():
    thesis_w = (0.5309, 1.7135, 2.0987)
    thesis_z = (1.541e-4, 3.797e-4, 7.363e-4)
    ex = joined_exact()
    P, K = two_structures()
    con = connect(P, K, Port((1,), (1,)), Port((1,), (1,)))
    for sysm in (ex, con):
        w, z = modal_properties(sysm)
        assert w.size == 3
        for wi, ti in zip(w, thesis_w):
            assert printed(wi, ti, 4), (wi, ti)
        for zi, ti in zip(z, thesis_z):
            assert printed(zi * 1e4, ti * 1e4, 3), (zi, ti)
    # Fig. 4.12 channel order: inputs (f1_I, f2_I, f2_II, f1_II), outputs likewise;
    # f2 and f3 act on the same joint DOF (index 1), z2 = z3 = joint acceleration
    Hc, He = frd(con, W), frd(ex, W)
    sel = [0, 1, 1, 2]
    np.testing.assert_allclose(Hc, He[:, sel][:, :, sel], rtol=0, atol=1e-10 * np.abs(He).max())


def test_dropped_modes_are_uncontrollable_unobservable_at_zero():
    P, K = two_structures()
    con = connect(P, K, Port((1,), (1,)), Port((1,), (1,)))
    A, B, C = (np.asarray(x) for x in (con.A, con.B, con.C))
    assert A.shape == (8, 8)
    lam = np.linalg.eigvals(A)
    small = np.sort(np.abs(lam))[:2]
    assert small.max() < 1e-6                     # a (split) double eigenvalue at s = 0
    ctrb, obsv = control.ctrb(A, B), control.obsv(A, C)
    assert np.linalg.matrix_rank(ctrb, 1e-9 * np.linalg.norm(ctrb)) == 6
    assert np.linalg.matrix_rank(obsv, 1e-9 * np.linalg.norm(obsv)) == 6
    # PBH at s = 0 fails for both
    assert np.linalg.svd(np.hstack([A, B]), compute_uv=False)[-1] < 1e-12
    assert np.linalg.svd(np.vstack([A, C]), compute_uv=False)[-1] < 1e-12
    red = remove_dropped_modes(con, 1)
    assert red.nstates == 6
    assert_same_frf(red, con, 1e-9)
    assert_same_eigs(red, joined_exact(), 1e-8)
    red2 = connect(P, K, Port((1,), (1,)), Port((1,), (1,)), remove_dropped=True)
    assert red2.nstates == 6
    red3 = remove_dropped_modes(con, 1, method="nearest_zero")
    assert_same_frf(red3, con, 1e-9)


def test_residual_term_makes_dropped_mode_spurious():
    """With a constant residual at the port the dropped pair becomes a real mode."""
    P, K = two_structures()
    Pr = control.ss(P.A, P.B, P.C, np.asarray(P.D) + 1e-3 * np.eye(2))
    con = connect(Pr, K, Port((1,), (1,)), Port((1,), (1,)))
    with pytest.raises(ValueError, match="expected 2 dropped states"):
        remove_dropped_modes(con, 1)
    w, _ = modal_properties(con)
    assert w.size == 4 and w[0] < 0.1        # spurious low-frequency mode
    red = remove_dropped_modes(con, 1, method="nearest_zero")
    w3, _ = modal_properties(red)
    np.testing.assert_allclose(w3, modal_properties(joined_exact())[0], rtol=2e-3)


def test_connect_equals_eq_4_12_and_explicit_inverse():
    P, K = two_structures()
    K11 = control.ss(K.A, np.asarray(K.B)[:, [1]], np.asarray(K.C)[[1]], np.asarray(K.D)[[1]][:, [1]])
    con = connect(P, K, Port((1,), (1,)), Port((1,), (1,)))
    cl = connect_lft(P, K11, Port((1,), (1,)))
    assert (cl.noutputs, cl.ninputs) == (1, 1)
    Hc = frd(con, W)
    np.testing.assert_allclose(frd(cl, W), Hc[:, :1, :1], rtol=1e-10)
    # F_l(P, -K^-1) with an explicit state-space inverse of K11 (reference only)
    E, F, G, H = (np.asarray(x) for x in (K11.A, K11.B, K11.C, K11.D))
    Hi = np.linalg.inv(H)
    Kinv = control.ss(E - F @ Hi @ G, F @ Hi, -Hi @ G, Hi)
    ref = lft_lower(P, -Kinv)
    np.testing.assert_allclose(frd(ref, W), Hc[:, :1, :1], rtol=1e-8)
    # FRD version of eq. 4.12 and of Fig. 4.12
    np.testing.assert_allclose(connect_lft(frd(P, W), frd(K11, W), Port((1,), (1,))),
                               Hc[:, :1, :1], rtol=1e-10)
    np.testing.assert_allclose(connect(frd(P, W), frd(K, W), Port((1,), (1,)), Port((1,), (1,))),
                               Hc, rtol=1e-9, atol=1e-12)


def random_structure(rng, n):
    X = rng.standard_normal((n, n))
    M = X @ X.T + n * np.eye(n)
    Y = rng.standard_normal((n, n))
    K = Y @ Y.T + 0.5 * np.eye(n)
    D = 0.02 * K + 0.01 * M
    return M, D, K


@settings(max_examples=12, deadline=None, derandomize=True)
@given(st.integers(0, 2**31 - 1), st.integers(2, 4), st.integers(2, 4), st.integers(1, 2))
def test_connect_mimo_random_structures(seed, n1, n2, ndof):
    rng = np.random.default_rng(seed)
    S1, S2 = random_structure(rng, n1), random_structure(rng, n2)
    d1 = rng.choice(n1, ndof, replace=False)
    d2 = rng.choice(n2, ndof, replace=False)
    P = mdk_statespace(*S1, outputs=ACC)
    K = mdk_statespace(*S2, outputs=ACC)
    pp, kp = Port(tuple(d1), tuple(d1)), Port(tuple(d2), tuple(d2))
    con = connect(P, K, pp, kp, channel_order="original")
    M, D, Kj, L2 = join_mdk(*S1, *S2, d1, d2)
    n = M.shape[0]
    L = np.vstack([np.hstack([np.eye(n1), np.zeros((n1, n - n1))]), L2])   # q_all = L q
    exact = mdk_statespace(M, D, Kj, force_map=L.T, sensor_map=L, outputs=ACC)
    assert_same_frf(con, exact, 1e-8)
    # eq. 4.12 on the (z1, f1) block, with K restricted to its attachment
    K11 = control.ss(K.A, np.asarray(K.B)[:, d2], np.asarray(K.C)[d2],
                     np.asarray(K.D)[np.ix_(d2, d2)])
    rest = np.setdiff1d(np.arange(n1), d1)
    if rest.size:
        cl = connect_lft(P, K11, pp)
        np.testing.assert_allclose(frd(cl, W), frd(con, W)[:, rest][:, :, rest],
                                   rtol=0, atol=1e-9 * np.abs(frd(con, W)).max())
    # realisation invariance: connecting similarity-transformed models
    T1 = rng.standard_normal((2 * n1, 2 * n1)) + 3 * np.eye(2 * n1)
    T2 = rng.standard_normal((2 * n2, 2 * n2)) + 3 * np.eye(2 * n2)
    con_t = connect(sim(P, T1), sim(K, T2), pp, kp, channel_order="original")
    assert_same_frf(con_t, con, 1e-8)
    red = remove_dropped_modes(con, ndof)
    assert red.nstates == 2 * n
    assert_same_eigs(red, exact, 1e-7)
    # symmetry: swapping the structures permutes channels only
    con2 = connect(K, P, kp, pp, channel_order="original")
    perm_o = np.r_[n2:n2 + n1, 0:n2]
    perm_i = np.r_[n2:n2 + n1, 0:n2]
    np.testing.assert_allclose(frd(con2, W)[:, perm_o][:, :, perm_i], frd(con, W),
                               rtol=0, atol=1e-9 * np.abs(frd(con, W)).max())


def test_connect_thesis_channel_order():
    rng = np.random.default_rng(8)
    S1, S2 = random_structure(rng, 3), random_structure(rng, 3)
    P = mdk_statespace(*S1, outputs=ACC)
    K = mdk_statespace(*S2, outputs=ACC)
    pp, kp = Port((0,), (0,)), Port((2,), (2,))
    th = frd(connect(P, K, pp, kp), W)
    og = frd(connect(P, K, pp, kp, channel_order="original"), W)
    order = [1, 2, 0, 3 + 2, 3 + 0, 3 + 1]    # (f1 = P non-port, f2, f3, f4 = K non-port)
    np.testing.assert_allclose(th, og[:, order][:, :, order], rtol=1e-12, atol=1e-14)
    # z2 == z3 rows and f2 == f3 columns (Fig. 4.12)
    np.testing.assert_allclose(th[:, 2], th[:, 3], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(th[:, :, 2], th[:, :, 3], rtol=1e-9, atol=1e-12)


def test_connect_errors():
    P = sdm_chain(**STRUCT_I, outputs=("displacement",))
    K = sdm_chain(**STRUCT_II, outputs=("displacement",))
    with pytest.raises(ValueError, match=r"static term D22 \+ H11 .* is singular.*acceleration-output"):
        connect(P, K, Port((1,), (1,)), Port((1,), (1,)))
    K11 = control.ss(K.A, np.asarray(K.B)[:, [1]], np.asarray(K.C)[[1]], [[0.0]])
    with pytest.raises(ValueError, match=r"D22 \+ H11"):
        connect_lft(P, K11, Port((1,), (1,)))
    Pa, Ka = two_structures()
    with pytest.raises(ValueError, match="p_port has 1 directions but k_port has 2"):
        connect(Pa, Ka, Port((1,), (1,)), Port((0, 1), (0, 1)))
    with pytest.raises(ValueError, match="channel_order"):
        connect(Pa, Ka, Port((1,), (1,)), Port((1,), (1,)), channel_order="abc")
    with pytest.raises(TypeError, match="must both be StateSpace or both FRD"):
        connect(Pa, frd(Ka, W), Port((1,), (1,)), Port((1,), (1,)))
    with pytest.raises(ValueError, match="2x2"):
        connect_lft(Pa, Ka, Port((1,), (1,)))
    with pytest.raises(ValueError, match="cannot remove 10 states"):
        remove_dropped_modes(Pa, 5)
    with pytest.raises(ValueError, match="expected 2 dropped states"):
        remove_dropped_modes(Pa, 1)
    with pytest.raises(ValueError, match="method must be"):
        remove_dropped_modes(Pa, 1, method="x")


def test_fig_4_13_blocks_with_corrected_signs():
    """Entries of the connected realisation, written out as in Fig. 4.13.

    The printed figure has a minus sign on every entry coupling the two
    structures or carrying f2/f3; these are the corrected (+) entries.
    """
    rng = np.random.default_rng(21)
    P = mdk_statespace(*random_structure(rng, 3), outputs=ACC)
    K = mdk_statespace(*random_structure(rng, 2), outputs=ACC)
    # P: f1 = inputs (0, 1), f2 = input 2; K: f3 = input 0, f4 = input 1
    con = connect(P, K, Port((2,), (2,)), Port((0,), (0,)))
    A, B, C, D = (np.asarray(x) for x in (P.A, P.B, P.C, P.D))
    E, F, G, H = (np.asarray(x) for x in (K.A, K.B, K.C, K.D))
    B1, B2, C1, C2 = B[:, :2], B[:, 2:], C[:2], C[2:]
    D11, D12, D21, D22 = D[:2, :2], D[:2, 2:], D[2:, :2], D[2:, 2:]
    F1, F2, G1, G2 = F[:, :1], F[:, 1:], G[:1], G[1:]
    H11, H12, H21, H22 = H[:1, :1], H[:1, 1:], H[1:, :1], H[1:, 1:]
    Q = np.linalg.inv(D22 + H11)
    sysm = np.block([
        [A - B2 @ Q @ C2, B2 @ Q @ G1, B1 - B2 @ Q @ D21, B2 @ Q @ H11, B2 @ Q @ H11, B2 @ Q @ H12],
        [F1 @ Q @ C2, E - F1 @ Q @ G1, F1 @ Q @ D21, F1 @ Q @ D22, F1 @ Q @ D22, F2 - F1 @ Q @ H12],
        [C1 - D12 @ Q @ C2, D12 @ Q @ G1, D11 - D12 @ Q @ D21, D12 @ Q @ H11, D12 @ Q @ H11, D12 @ Q @ H12],
        [H11 @ Q @ C2, D22 @ Q @ G1, H11 @ Q @ D21, H11 @ Q @ D22, H11 @ Q @ D22, D22 @ Q @ H12],
        [H11 @ Q @ C2, D22 @ Q @ G1, H11 @ Q @ D21, H11 @ Q @ D22, H11 @ Q @ D22, D22 @ Q @ H12],
        [H21 @ Q @ C2, G2 - H21 @ Q @ G1, H21 @ Q @ D21, H21 @ Q @ D22, H21 @ Q @ D22, H22 - H21 @ Q @ H12],
    ])
    got = np.block([[np.asarray(con.A), np.asarray(con.B)], [np.asarray(con.C), np.asarray(con.D)]])
    np.testing.assert_allclose(got, sysm, rtol=1e-10, atol=1e-12)


def test_more_input_errors():
    with pytest.raises(ValueError, match="A must be square"):
        modal_properties(np.ones((2, 3)))
    with pytest.raises(ValueError, match="mass matrix M is not symmetric"):
        mdk_statespace([[1.0, 0.5], [0.0, 1.0]], np.eye(2), np.eye(2))
    with pytest.raises(ValueError, match="D has 3 rows, expected 2"):
        mdk_statespace(np.eye(2), np.eye(3), np.eye(2))
    with pytest.raises(ValueError, match="force_map has 3 rows, expected 2"):
        mdk_statespace(np.eye(2), np.eye(2), np.eye(2), force_map=np.ones((3, 1)))
    with pytest.raises(ValueError, match="damping must be >= 0"):
        sdm_chain((1.0,), (-0.1,), (1.0,))
    with pytest.raises(ValueError, match="K contains NaN or inf"):
        mdk_statespace(np.eye(1), np.eye(1), [[np.nan]])
    with pytest.raises(ValueError, match="sdm_block takes scalar m"):
        sdm_block([1.0, 2.0], 0.1, 1.0)
    with pytest.raises(ValueError, match="2 blocks need 1 couplings, got 2"):
        series_sdm_lft([(1, 0.1, 1), (1, 0.1, 1)], couplings=[(1, 0.1), (1, 0.1)])
    with pytest.raises(ValueError, match="outputs repeats a quantity"):
        sdm_chain(**STRUCT_I, outputs=("velocity", "velocity"))
    with pytest.raises(ValueError, match="stiffness and damping must be"):
        plate_on_beam(2.0, 0.5, (1.0, 1.0), (0.1, 0.1, 0.1), SENSORS, ACTUATORS)
    with pytest.raises(ValueError, match="radii r must be >= 0"):
        plate_on_beam(**PLATE, sensors=SENSORS, actuators=[(-0.1, 0.0, 0.0)])
    with pytest.raises(ValueError, match="dofs1 and dofs2 must have the same length"):
        join_mdk(*chain_mdk(**STRUCT_I), *chain_mdk(**STRUCT_II), [0, 1], [1])
    with pytest.raises(ValueError, match="dofs2=\\[2\\] is out of range"):
        join_mdk(*chain_mdk(**STRUCT_I), *chain_mdk(**STRUCT_II), [1], [2])
    with pytest.raises(ValueError, match="geometry has 2 columns, expected 1"):
        modify(sdm_chain(**STRUCT_I), np.eye(2), Port((1,), (5,)), geometry=np.eye(2))
    P, K = two_structures()
    with pytest.raises(ValueError, match="singular at frequency index 0"):
        connect_lft(frd(P, W), -frd(P, W)[:, 1:, 1:], Port((1,), (1,)))


def test_interface_system_spring_rigid_limit_and_open():
    # displacement outputs: a spring k_c between m2 of I and m2 of II
    PI = sdm_chain(**STRUCT_I, outputs=("displacement",))
    PII = sdm_chain(**STRUCT_II, outputs=("displacement",))
    G = interface_system(PI, PII, Port((1,), (1,)), Port((1,), (1,)), channel_order="original")
    assert (G.noutputs, G.ninputs) == (5, 5)
    kc = 0.7
    sprung = lft_lower(G, np.array([[kc]]))
    M1, D1, K1 = chain_mdk(**STRUCT_I)
    M2, D2, K2 = chain_mdk(**STRUCT_II)
    import scipy.linalg as sla
    M, D, K = sla.block_diag(M1, M2), sla.block_diag(D1, D2), sla.block_diag(K1, K2)
    e = np.array([0.0, 1.0, 0.0, -1.0])
    assert_same_frf(sprung, mdk_statespace(M, D, K + kc * np.outer(e, e), outputs=("displacement",)))
    # Z = 0: the two structures apart
    apart = lft_lower(G, np.zeros((1, 1)))
    assert_same_frf(apart, control.append(PI, PII))
    # acceleration outputs: a very stiff joint (force = kappa * relative acceleration)
    P, Kst = two_structures()
    Ga = interface_system(P, Kst, Port((1,), (1,)), Port((1,), (1,)))
    rigid = connect(P, Kst, Port((1,), (1,)), Port((1,), (1,)))
    stiff = lft_lower(Ga, np.array([[1e7]]))
    Hr = frd(rigid, W)
    np.testing.assert_allclose(frd(stiff, W), Hr, rtol=0, atol=1e-5 * np.abs(Hr).max())
    # FRD version
    np.testing.assert_allclose(
        interface_system(frd(P, W), frd(Kst, W), Port((1,), (1,)), Port((1,), (1,))),
        frd(Ga, W), rtol=1e-12, atol=1e-14)
    with pytest.raises(ValueError, match="p_port has 1 directions but k_port has 2"):
        interface_system(P, Kst, Port((1,), (1,)), Port((0, 1), (0, 1)))


def test_similar_realisations_share_the_transfer_function_but_not_the_matrices():
    from cfs_support.assembly import similar_realisations, sdm_chain
    from cfs_support.lft import frd
    P = sdm_chain((1.0, 2.0), (0.001, 0.002), (1.0, 3.0), outputs=("acceleration",))
    w = np.geomspace(0.2, 4, 300)
    H = frd(P, w)
    reals = similar_realisations(P, seed=3)
    assert set(reals) == {"original", "block-modal", "balanced", "random S"}
    for name, R in reals.items():
        assert np.max(np.abs(frd(R, w) - H)) <= 1e-10 * np.max(np.abs(H)), name
        if name != "original":
            assert np.max(np.abs(R.A - P.A)) > 1e-3, f"{name} is not a different realisation"
    with pytest.raises(TypeError, match="needs a StateSpace"):
        similar_realisations(np.eye(2))


def test_plate_state_space_equals_eq_4_10_written_in_the_frequency_domain():
    from cfs_support.assembly import plate_frf_eq_4_10, plate_on_beam
    from cfs_support.lft import frd
    geom = dict(mass=1.5, inertia=0.04, stiffness=(30.0, 45.0, 2.0), damping=(0.01, 0.02, 0.002))
    sensors = [(0.1, 0.3, 0.3 + np.pi / 2), (0.2, 2.0, 2.0 - np.pi / 2)]
    actuators = [(0.15, 1.0, 0.2), (0.0, 0.0, 1.1), (0.1, 4.0, 4.5)]
    w = np.geomspace(0.5, 50, 400)
    H = plate_frf_eq_4_10(w, **geom, sensors=sensors, actuators=actuators)
    G = frd(plate_on_beam(**geom, sensors=sensors, actuators=actuators), w)
    assert H.shape == (400, 2, 3)
    assert np.max(np.abs(G - H)) <= 1e-12 * np.max(np.abs(H))
