"""Tests of the Str2 truth simulator and its fixtures (thesis 5.5-5.7)."""
import copy
import math

import numpy as np
import pytest
import scipy.linalg as sla

from cfs_support import truth
from cfs_support.truth import str2

TOTAL_MASS_5_5_1 = 1.48        # kg
LENGTH_5_5_1 = 0.38            # m
CFS_MASS_5_5_1 = 7.78          # kg
BAND_FLEX = (10.0, 13.0)       # documented band for "about 12" / "about 11" rad/s
EXCITER_BASE_BAND = (25.0, 31.0)   # 5.6.2: "a mode at 28 rad/sec" in direction 2


@pytest.fixture(scope="module")
def params():
    return str2.load_parameters()


@pytest.fixture(scope="module")
def rigid_params(params):
    """The committed parameters with a rigid bolt (the limit of the compliant joint)."""
    p = copy.deepcopy(params)
    p["bolt"]["rotational_stiffness"] = None
    return p


@pytest.fixture(scope="module")
def bolted(rigid_params):
    return str2.str2_bolted_to_cfs(rigid_params)


@pytest.fixture(scope="module")
def hinged(params):
    return str2.str2_bolted_to_cfs(params, attachment="hinge")


def _peak(sys, out, inp, band, n=400, ratio_to=None):
    w = np.linspace(band[0], band[1], n)
    H = str2.frequency_response(sys, w)
    h = H[:, out, inp] if ratio_to is None else H[:, out, inp] / H[:, ratio_to, inp]
    return np.max(np.abs(h))


# --- Str2 itself -------------------------------------------------------------
def test_mass_budget_and_geometry(params):
    mb = str2.mass_budget(params)
    assert mb["total"] == pytest.approx(TOTAL_MASS_5_5_1, abs=1e-12)
    assert mb["fasteners"] > 0
    assert mb["total"] / CFS_MASS_5_5_1 == pytest.approx(0.19, abs=0.005)   # "about 19%"
    L = params["strips"]["free_length"] + sum(b["height"] for b in params["blocks"])
    assert L == pytest.approx(LENGTH_5_5_1, abs=1e-9)
    # the mass matrix carries the whole budget in each translation direction
    d = str2.str2_mdk(params)
    for idx in ([0, 4], [2, 6]):
        rigid = np.zeros(9)
        rigid[idx] = 1.0
        # rigid translation: the strip (beam) shape functions interpolate it exactly
        assert rigid @ d["M"] @ rigid == pytest.approx(TOTAL_MASS_5_5_1, rel=1e-12)
        assert np.allclose(d["K_elastic"] @ rigid, 0.0, atol=1e-9)


def test_clamped_and_bolted_flexible_mode(rigid_params):
    wc = str2.clamped_modes(rigid_params)
    w_clamped = wc["dir1"][0]
    w_bolted, z_bolted = str2.bolted_flexible_mode(rigid_params)
    print(f"clamped {w_clamped:.4f} rad/s, bolted {w_bolted:.4f} rad/s (zeta {z_bolted:.4f})")
    assert BAND_FLEX[0] <= w_clamped <= BAND_FLEX[1]
    assert BAND_FLEX[0] <= w_bolted <= BAND_FLEX[1]
    # the tuning rule of tune_parameters: equal log misses of 12 (clamped) and 11 (bolted)
    w_bolted_undamped = str2.bolted_flexible_mode(rigid_params, damped=False)
    assert math.log(w_clamped / 12.0) + math.log(w_bolted_undamped / 11.0) == \
        pytest.approx(0.0, abs=1e-8)
    assert w_bolted == pytest.approx(w_bolted_undamped, rel=1e-3)
    # exactly one direction-1 mode with mass #1 clamped in 5-40 rad/s, none in direction 2
    assert np.sum((wc["dir1"] > 5) & (wc["dir1"] < 40)) == 1
    assert np.all(wc["dir2"] > 40)
    assert wc["zeta_dir1"][0] == pytest.approx(0.01, rel=1e-6)


def test_scaled_strips_moves_the_flexible_mode_as_the_beam_theory_says(params):
    """EI ~ t^3 plus a gravity (pendulum) stiffness that does not depend on t: the
    clamped mode's omega^2 is affine in t^3 (the strips are a small part of the mass).
    The total mass stays 1.48 kg and the input is untouched."""
    t0 = params["strips"]["thickness"]
    facs = (0.9, 1.0, 1.1)
    w2 = []
    for fac in facs:
        p = str2.scaled_strips(params, fac)
        assert p["strips"]["thickness"] == pytest.approx(fac * t0, rel=1e-14)
        assert str2.mass_budget(p)["total"] == pytest.approx(1.48, rel=1e-12)
        w2.append(str2.clamped_modes(p, damped=False)["dir1"][0] ** 2)
    slope_lo = (w2[1] - w2[0]) / (facs[1] ** 3 - facs[0] ** 3)
    slope_hi = (w2[2] - w2[1]) / (facs[2] ** 3 - facs[1] ** 3)
    assert slope_hi == pytest.approx(slope_lo, rel=0.02) and slope_lo > 0
    assert 0 < w2[1] - slope_lo < w2[1]              # a positive t-independent (gravity) part
    assert str2.bolted_flexible_mode(str2.scaled_strips(params, 0.9), damped=False) < \
        str2.bolted_flexible_mode(params, damped=False)
    assert params["strips"]["thickness"] == t0
    with pytest.raises(ValueError, match="thickness_factor"):
        str2.scaled_strips(params, 0.0)


def test_direction2_only_rigid_body_motion(params):
    """Direction 2 (5.5.1): no elastic mode in 5-40 rad/s, free or clamped."""
    d = str2.str2_mdk(params, gravity=False)
    idx = [2, 3, 6, 7]
    w2 = sla.eigh(d["K_elastic"][np.ix_(idx, idx)], d["M"][np.ix_(idx, idx)], eigvals_only=True)
    w = np.sqrt(np.abs(w2))
    assert np.sum(w < 1e-3) == 2              # translation and rocking: rigid-body modes
    assert np.all(w[w > 1e-3] > 40.0)
    # with mass #1 clamped as well
    assert str2.clamped_modes(params)["dir2"][0] > 40.0


def test_gravity_terms_give_the_compound_pendulum(params):
    """Direction 2 is nearly rigid: pinned at the top face of mass #1 the hanging
    Str2 rocks at sqrt(m g d / I_pivot) (independent rigid-body formula)."""
    d = str2.str2_mdk(params)
    idx = [2, 3, 6, 7]
    M = d["M"][np.ix_(idx, idx)]
    K = d["K"][np.ix_(idx, idx)].copy()
    c1 = d["c1"]
    t = np.array([1.0, c1, 0.0, 0.0])                       # top-face translation
    K += 1e9 * np.outer(t, t)                               # pin
    w = np.sqrt(sla.eigh(K, M, eigvals_only=True)[0])
    # rigid rotation about the top face of mass #1: v(z) = -(z_top - z) * angle
    blk = params["blocks"]
    L = params["strips"]["free_length"]
    z2 = c1 + (blk[0]["height"] / 2 + L + blk[1]["height"] / 2)  # depth of mass #2 c.g.
    r = np.array([-c1, 1.0, -z2, 1.0])                      # rigid rocking shape (per rad)
    I_pivot = r @ M @ r
    m = d["weight"] / params["gravity"]
    # first moment of mass below the pivot (M-weighted rigid translation vs rocking)
    tr = np.array([1.0, 0.0, 1.0, 0.0])
    md = -(tr @ M @ r)
    w_formula = math.sqrt(m * params["gravity"] * (md / m) / I_pivot)
    assert w == pytest.approx(w_formula, rel=2e-3)


# --- bolted to the CFS (5.5.4-5.6) -------------------------------------------
def test_bolted_combined_modes(bolted, rigid_params):
    w, z = str2.damped_modes(bolted, band=(0.5, 45.0))
    print("bolted modes", np.round(w, 3))
    # first bending pair moves from 5.56/5.60 down towards "about 4.7" (5.6)
    assert 4.4 < w[0] < w[1] < 5.0
    # Str2's flexible mode appears between the CFS torsion (10.26) and 2nd bending pair (14)
    wf, _ = str2.bolted_flexible_mode(rigid_params)
    assert np.min(np.abs(w - wf)) < 1e-6
    assert 10.5 < wf < 13.0
    # the Case-2 exciter-base mode is not structural: nothing at 25-31 rad/s in the joined system
    assert not np.any((w > EXCITER_BASE_BAND[0]) & (w < EXCITER_BASE_BAND[1]))
    assert bolted.ninputs == 6 and bolted.noutputs == 10
    assert list(bolted.output_labels[6:]) == ["str2_acc1_d1", "str2_acc2_d1",
                                              "str2_acc1_d2", "str2_acc2_d2"]


def test_bolt_versus_hinge(bolted, hinged):
    """A hinge (rotations free) hangs Str2 as a pendulum under the plate: two
    extra low modes, the first pair lower, and no Str2 flexible mode near 11-12."""
    wb, _ = str2.damped_modes(bolted, band=(0.5, 45.0))
    wh, _ = str2.damped_modes(hinged, band=(0.5, 45.0))
    assert len(wh) == len(wb) + 1      # +2 pendulum modes, -1 flexible mode
    assert np.sum((wh > 5.0) & (wh < 8.0)) == 2
    assert np.sum((wb > 5.0) & (wb < 8.0)) == 0
    assert wh[0] < wb[0] - 0.2
    assert not np.any((wh > 10.5) & (wh < 13.5))


def test_bolted_equals_direct_dof_substitution(rigid_params):
    """Independent assembly: substitute u1, v1, theta = CFS bottom centre and
    phi1 = psi1 = 0 directly into the DOF vector (no null space) and compare
    eigenvalues and FRFs with the constrained route of truth.bolted_assembly.
    (Pure assembly algebra: Str2's weight on the CFS bays, gravity_stiffening=True, is tested
    separately against build_mdk.)
    """
    cfs = truth.build_mdk()
    d = str2.str2_mdk(rigid_params)
    Tbc = truth.bottom_centre_map()
    free = [4, 5, 6, 7]                               # u2, phi2, v2, psi2
    # full DOFs [q_cfs (9), q_str2 (9)] = T [q_cfs, q_free]
    T = np.zeros((18, 13))
    T[:9, :9] = np.eye(9)
    T[9 + 0, :9] = Tbc[0]                               # u1 (top face = c.g. when phi1 = 0)
    T[9 + 2, :9] = Tbc[1]                               # v1
    T[9 + 8, :9] = Tbc[2]                               # theta
    for j, k in enumerate(free):
        T[9 + k, 9 + j] = 1.0
    Ms, Ds, Ks = (T.T @ sla.block_diag(cfs[X], d[X]) @ T for X in ("M", "D", "K"))
    a = str2.str2_bolted_mdk(rigid_params, gravity_stiffening=False)
    w_direct = np.sort(np.sqrt(sla.eigh(Ks, Ms, eigvals_only=True)))
    w_null = np.sort(np.sqrt(sla.eigh(a["K"], a["M"], eigvals_only=True)))
    assert np.allclose(w_direct, w_null, rtol=1e-9)
    # FRF voice coil 1 -> Str2 accelerometer 2 (direction 1 and 2), force inputs
    sys = str2.str2_bolted_to_cfs(rigid_params, proof_mass_input="force", gravity_stiffening=False)
    w = np.array([3.0, 4.6, 8.0, 11.0, 11.8, 20.0])
    H = str2.frequency_response(sys, w)
    C2 = np.vstack([str2.sensor_rows(rigid_params, 1), str2.sensor_rows(rigid_params, 2)])
    Cs = np.hstack([np.zeros((4, 9)), C2]) @ T
    Bs = T.T @ np.vstack([cfs["B_vc"], np.zeros((9, 3))])
    for i, wi in enumerate(w):
        X = np.linalg.solve(-wi ** 2 * Ms + 1j * wi * Ds + Ks, Bs)
        Hd = -wi ** 2 * (Cs @ X)
        assert np.allclose(H[i, 6:, :3], Hd, rtol=1e-7, atol=1e-12)


def test_cross_axis_shows_direction1_mode_in_direction2(params):
    """5.6.2: the 11 rad/s bending peak in direction-2 data is cross-axis pickup."""
    wf, _ = str2.bolted_flexible_mode(params)
    band = (wf - 0.3, wf + 0.3)
    with_ca = str2.str2_bolted_to_cfs(params, direction=2)
    without = str2.str2_bolted_to_cfs(params, direction=2, cross_axis=False)
    # vc1 -> accelerometer 2 sensing direction 2
    assert _peak(with_ca, 7, 0, band) > 2.0 * _peak(without, 7, 0, band)
    rows = str2.sensor_rows(params, 1)
    assert rows[1, 6] == pytest.approx(params["accelerometers"][1]["cross_axis"])
    assert rows[1, 4] == pytest.approx(1.0)


# --- fixtures (5.5.2-5.5.3) --------------------------------------------------
@pytest.mark.parametrize("case,direction", [(1, 1), (1, 2), (2, 1), (2, 2), (3, 1), (3, 2)])
def test_fixtures_stable_with_and_without_mass(params, case, direction):
    for dm in (0.0, params["modification_mass"]):
        sys = str2.str2_case_truth(case, dm, direction=direction, params=params)
        assert np.max(np.linalg.eigvals(sys.A).real) < 0


def test_case2_exciter_base_mode_direction2(params):
    w2, _ = str2.damped_modes(str2.str2_case_truth(2, direction=2, params=params))
    in_band = (w2 > EXCITER_BASE_BAND[0]) & (w2 < EXCITER_BASE_BAND[1])
    assert np.sum(in_band) == 1
    print("case 2 direction-2 fixture mode", w2[in_band])
    modes = str2.case_modes(2, direction=2, params=params, band=EXCITER_BASE_BAND)
    assert modes[0]["energy"]["body"] > 0.3          # the exciter body moves: a fixture mode
    # it dominates the measured direction-2 response (acc2 / LVDT, 5.5.2)
    sys = str2.str2_case_truth(2, direction=2, params=params)
    assert _peak(sys, 1, 0, (26, 30), ratio_to=2) > 10 * _peak(sys, 1, 0, (5, 20), ratio_to=2)
    # Case 1 and the ideal Case 3 have nothing there in direction 2
    for case in (1, 3):
        w, _ = str2.damped_modes(str2.str2_case_truth(case, direction=2, params=params))
        assert not np.any((w > EXCITER_BASE_BAND[0]) & (w < EXCITER_BASE_BAND[1])), case
    # direction 1 of Case 2: the clamps at ~100 rad/s (Fig. 5.7), flexible mode present
    m1 = str2.case_modes(2, direction=1, params=params, band=(5, 150))
    body = max(m1, key=lambda m: m["energy"]["body"])
    assert body["omega"] == pytest.approx(100.0, rel=1e-3)
    flex = [m for m in m1 if m["direction"] == 1 and m["energy"]["u2"] > 0.9]
    assert len(flex) == 1 and 10.0 < flex[0]["omega"] < 12.0


def test_case1_pendulum_modes_dominate(params):
    """5.6.1: in Case 1 pendulum modes dominate and the flexible mode is not seen."""
    sys = str2.str2_case_truth(1, direction=1, params=params)
    modes = [m for m in str2.case_modes(1, direction=1, params=params, band=(0.5, 60))
             if m["direction"] == 1]
    wf, _ = str2.bolted_flexible_mode(params)
    assert len(modes) == 2 and all(m["omega"] < wf - 2.0 for m in modes)
    # acc2 / LVDT (the thesis's actuator-displacement-to-acceleration FRF)
    pend = _peak(sys, 1, 0, (2.0, 9.5), ratio_to=2)
    flex = _peak(sys, 1, 0, (10.0, 13.5), ratio_to=2)
    assert pend > 10.0 * flex
    # Case 2 (rod, rotation restrained) does show the flexible mode as a resonance
    sys2 = str2.str2_case_truth(2, direction=1, params=params)
    assert _peak(sys2, 1, 0, (10.0, 12.0), ratio_to=2) > 5.0 * _peak(sys2, 1, 0, (7.0, 9.0), ratio_to=2)
    # and direction 2 of Case 1 has the same two pendulum modes (Table 5.5: 8.347 in both)
    m2 = [m["omega"] for m in str2.case_modes(1, direction=2, params=params, band=(0.5, 60))
          if m["direction"] == 2]
    assert np.allclose(sorted(m2), sorted(m["omega"] for m in modes), rtol=0.01)


def test_displacement_tracking_hides_colocated_mass(params):
    """5.5.3: a mass colocated with the displacement-tracking exciter is invisible."""
    w = np.linspace(3.0, 40.0, 60)

    def t_acc2(dm, at):
        H = str2.frequency_response(str2.str2_case_truth(2, dm, 1, params, modification_at=at), w)
        return H[:, 1, 0] / H[:, 2, 0]
    base = t_acc2(0.0, None)
    colocated = t_acc2(0.614, 1)
    remote = t_acc2(0.614, 2)
    err_c = np.max(np.abs(colocated / base - 1))
    err_r = np.max(np.abs(remote / base - 1))
    assert err_c < 0.05 and err_r > 1.0
    # the loop tracks: LVDT / command ~ 1 in the band
    H = str2.frequency_response(str2.str2_case_truth(2, 0.0, 1, params), np.array([1.0, 5.0]))
    assert np.allclose(np.abs(H[:, 2, 0]), 1.0, atol=0.01)


def test_case3_ports_reciprocal_and_colocated(params):
    sys = str2.str2_case_truth(3, direction="both", params=params)
    assert list(sys.input_labels) == ["force_d1_m1", "torque_r2_m1", "force_d2_m1", "torque_r1_m1"]
    assert list(sys.output_labels)[2:4] == ["acc_d1_m1", "rotacc_r2_m1"]
    w = np.array([2.0, 7.0, 11.0, 30.0])
    H = str2.frequency_response(sys, w)
    # Maxwell reciprocity (symmetric M, D, K): force -> rotation = torque -> translation
    assert np.allclose(H[:, 3, 0], H[:, 2, 1], rtol=1e-9)
    assert np.allclose(H[:, 7, 2], H[:, 6, 3], rtol=1e-9)
    # colocated driving point at high frequency: accelerance -> positive real (mass line)
    Hh = str2.frequency_response(sys, np.array([2000.0]))
    assert Hh[0, 2, 0].real > 0 and abs(Hh[0, 2, 0].imag) < 0.2 * Hh[0, 2, 0].real


def test_measure_frf_sees_the_fixture_mode(params):
    """A fast simulated chirp experiment (measure_frf) on Case 2 direction 2."""
    from cfs_support import experiment
    sys = str2.str2_case_truth(2, direction=2, params=params)
    w, H = experiment.measure_frf(sys, rng=3, noise=0.01, n_avg=1, record=40.96)
    T = H[:, 1, 0] / H[:, 2, 0]
    sel = (w > 10) & (w < 60)
    w_peak = w[sel][np.argmax(np.abs(T[sel]))]
    assert abs(w_peak - 28.0) < 1.0


def test_regeneration_reproduces_committed_file(params):
    p = str2.tune_parameters()
    assert p["strips"]["thickness"] == pytest.approx(params["strips"]["thickness"], rel=1e-9)
    for dd in ("1", "2"):
        assert p["cases"]["2"]["base"]["stiffness"][dd] == pytest.approx(
            params["cases"]["2"]["base"]["stiffness"][dd], rel=1e-6)
    assert p["strips"]["beta_dir1"] == pytest.approx(params["strips"]["beta_dir1"], rel=1e-6)


# --- bad input ---------------------------------------------------------------
def test_bad_inputs(params):
    with pytest.raises(ValueError, match="unknown case 4"):
        str2.str2_case_truth(4)
    with pytest.raises(ValueError, match="unknown case"):
        str2.case_description("Case 1")
    with pytest.raises(ValueError, match="modification_mass must be >= 0"):
        str2.str2_case_truth(1, -0.614)
    with pytest.raises(ValueError, match="modification_mass must be >= 0"):
        str2.str2_mdk(params, modification_mass=-1.0)
    with pytest.raises(ValueError, match="modification_mass must be finite"):
        str2.str2_case_truth(2, float("nan"))
    with pytest.raises(ValueError, match="modification_mass must be a number"):
        str2.str2_case_truth(2, "heavy")
    with pytest.raises(ValueError, match="direction must be 1 or 2 for case 1"):
        str2.str2_case_truth(1, direction="both")
    with pytest.raises(ValueError, match="direction must be 1, 2 or 'both'"):
        str2.str2_bolted_to_cfs(params, direction=3)
    with pytest.raises(ValueError, match="attachment must be 'bolt' or 'hinge'"):
        str2.str2_bolted_to_cfs(params, attachment="weld")
    with pytest.raises(ValueError, match="twist_port is only available on the ideal fixture"):
        str2.str2_case_truth(2, twist_port=True)
    with pytest.raises(ValueError, match="modification_at must be mass 1 or 2"):
        str2.str2_case_truth(2, 0.614, modification_at=3)
    bad = copy.deepcopy(params)
    bad["blocks"][1]["mass"] = 0.0
    with pytest.raises(ValueError, match="block 'mass2': mass must be a positive number"):
        str2.str2_case_truth(1, params=bad)
    bad = copy.deepcopy(params)
    bad["blocks"][0]["mass"] = -0.7
    with pytest.raises(ValueError, match="block 'mass1': mass must be a positive number"):
        str2.str2_bolted_to_cfs(bad)
    bad = copy.deepcopy(params)
    bad["exciter"]["moving_mass"] = 0.0
    with pytest.raises(ValueError, match="exciter moving_mass must be a positive mass"):
        str2.str2_case_truth(2, params=bad)
    with pytest.raises(TypeError, match="params must be a Str2 parameter dict"):
        str2.str2_mdk([1, 2])
    with pytest.raises(ValueError, match="must be strictly increasing"):
        str2.frequency_response(str2.str2_case_truth(3), [2.0, 1.0])


def test_measure_case_frf_divides_out_the_lvdt(params):
    """Noise-free simulated experiment: acc / LVDT equals the exact ratio of the
    ZOH-sampled system (the DAQ filters cancel), and the filters keep the
    sampled ratio close to the continuous one (no staircase aliasing)."""
    from cfs_support import experiment
    w, H, lab = str2.measure_case_frf(2, direction=1, rng=0, noise=0.0, n_avg=1,
                                      record=4 * 40.96, grid="excitation", params=params)
    assert H.shape == (w.size, 2, 1) and lab["inputs"] == ["lvdt"]
    sys = str2.str2_case_truth(2, direction=1, params=params)
    sel = (w > 3.0) & (w < 60.0)
    Hz = experiment.exact_frf(sys, w[sel], fs=200.0)
    assert np.allclose(H[sel], Hz[:, :2, :] / Hz[:, 2:3, :], rtol=1e-4)
    Hc = str2.frequency_response(sys, w[sel])
    assert np.max(np.abs(H[sel] / (Hc[:, :2, :] / Hc[:, 2:3, :]) - 1)) < 0.01
    # the filters are really in the model and really cancel in the ratio
    raw = str2.str2_case_truth(2, direction=1, params=params, antialias=False,
                               command_filter=False)
    assert raw.nstates == sys.nstates - 4 - 3 * 4      # command filter, 3 DAQ channels
    Hr = str2.frequency_response(raw, w[sel])
    assert np.allclose(Hr[:, :2, :] / Hr[:, 2:3, :], Hc[:, :2, :] / Hc[:, 2:3, :], rtol=1e-8)


def test_bolted_options(params):
    sys = str2.str2_bolted_to_cfs(params, str2_inputs=True, direction=1)
    assert list(sys.input_labels[6:]) == ["F1_m1", "F2_m1", "F1_m2", "F2_m2"]
    assert list(sys.output_labels[6:]) == ["str2_acc1_d1", "str2_acc2_d1"]
    # Maxwell reciprocity through the joint (force inputs, accelerations):
    # proof-mass force j -> Str2 accelerometer ~ Str2 force -> CFS accelerometer is not
    # colocated, so check the Str2 driving point instead: F1_m2 -> mass-2 acceleration
    # has the mass line 1/m2 above the flexible mode (no cross-axis, no twist from F1)
    sysn = str2.str2_bolted_to_cfs(params, str2_inputs=True, direction=1, cross_axis=False,
                                   proof_mass_input="force")
    H = str2.frequency_response(sysn, np.array([60.0]))
    m2 = str2.mass_budget(params)["mass2"]
    assert H[0, 7, 8].real == pytest.approx(1.0 / m2, rel=0.1)
    # truth.bolted_assembly's hanging-mass estimate would take only mass #1's share
    a = str2.str2_bolted_mdk(params)
    T2 = str2.top_face_map(a["str2"]["c1"])[:, a["keep"]]
    t = np.linalg.lstsq(T2, np.array([1.0, 0.0, 0.0]), rcond=None)[0]
    M2 = a["str2"]["M"][np.ix_(a["keep"], a["keep"])]
    assert t @ M2 @ t < 0.6 * str2.mass_budget(params)["total"]
    # ... so the bolted truth hangs Str2's whole weight on the plate explicitly: the docked K with and
    # without stiffening differs by exactly the CFS bays' stiffening under a 1.48 kg bottom mass
    # (build_mdk's independent path: a rigid mass at the bottom centre), mapped through the same L
    cfs_p = truth.load_parameters()
    m_tot = str2.mass_budget(params)["total"]
    a_t = str2.str2_bolted_mdk(params, gravity_stiffening=True)
    a_f = str2.str2_bolted_mdk(params, gravity_stiffening=False)
    dK_cfs = (truth.build_mdk(cfs_p, mass_at_bottom_centre=m_tot, gravity_stiffening=True)["K"]
              - truth.build_mdk(cfs_p, mass_at_bottom_centre=m_tot, gravity_stiffening=False)["K"])
    n2 = a_t["n2"]
    L = a_t["L"]
    assert np.allclose(a_f["L"], L, atol=0.0)
    dK = L.T @ np.block([[dK_cfs, np.zeros((9, n2))], [np.zeros((n2, 9)), np.zeros((n2, n2))]]) @ L
    scale = np.max(np.abs(a_t["K"]))
    assert np.max(np.abs(dK)) > 1e-6 * scale                      # the stiffening is not negligible
    assert np.allclose(a_t["K"] - a_f["K"], dK, atol=1e-12 * scale)   # rounding of K's entries only


def test_case_description(params):
    c1, c2, c3 = (str2.case_description(c, params) for c in (1, 2, 3))
    assert (c1["exciter_at"], c1["modification_at"], c1["connector"]) == (2, 1, "o_ring_flexure")
    assert (c2["exciter_at"], c2["modification_at"], c2["connector"]) == (1, 2, "threaded_rod")
    assert c1["base"] is None and c2["base"]["mass"] > 0
    assert c3["wire_length"] is None


def test_bolted_antialias_is_the_butterworth_on_every_output(rigid_params, bolted):
    from scipy.signal import butter, freqs
    sys = str2.str2_bolted_to_cfs(rigid_params, antialias=True)
    w = np.array([5.0, 11.8, 60.0, 300.0])
    b, a = butter(4, 2 * np.pi * 100.0, analog=True)
    _, h = freqs(b, a, worN=w)
    assert np.allclose(str2.frequency_response(sys, w),
                       h[:, None, None] * str2.frequency_response(bolted, w), rtol=1e-8)


def _fbs_join(Hc, Hs, B, sens):
    """Frequency-based substructuring (Lagrange multipliers, exact constraints):
    CFS (vc/pm inputs, ports) + Str2 Case-3 ports -> Str2 sensors and CFS sensors."""
    si, so = [0, 1, 2, 3, 4], [2, 3, 6, 7, 8]
    out = []
    for k in range(Hc.shape[0]):
        Ygg = np.zeros((8, 8), complex)
        Ygg[:3, :3] = Hc[k][6:9, 6:9]
        Ygg[3:, 3:] = Hs[k][np.ix_(so, si)]
        Ygi = np.zeros((8, 6), complex)
        Ygi[:3] = Hc[k][6:9, :6]
        Yog = np.zeros((10, 8), complex)
        Yog[:6, :3] = Hc[k][:6, 6:9]
        Yog[6:, 3:] = Hs[k][np.ix_(sens, si)]
        Yoi = np.zeros((10, 6), complex)
        Yoi[:6] = Hc[k][:6, :6]
        out.append(Yoi - Yog @ B.T @ np.linalg.solve(B @ Ygg @ B.T, B @ Ygi))
    return np.array(out)


@pytest.mark.parametrize("attachment", ["bolt", "hinge"])
def test_ideal_case3_joined_to_cfs_ports_reproduces_the_truth(rigid_params, attachment):
    """Case 3 exposes every motion the bolt constrains (translations, both
    rotations, twist) at the bolt point: joining its exact model to the CFS
    bottom-centre ports (independent frequency-based substructuring) gives the
    bolted truth; dropping the two rotation constraints gives the hinged one.
    (Pure assembly algebra: Str2's weight on the CFS bays, gravity_stiffening=True, is tested
    separately against build_mdk.)
    """
    cfs = truth.cfs_truth(extra_ports=True, proof_mass_input="force")
    s3 = str2.str2_case_truth(3, direction="both", twist_port=True, params=rigid_params)
    joined = str2.str2_bolted_to_cfs(rigid_params, attachment=attachment, proof_mass_input="force",
                                    gravity_stiffening=False)
    w = np.array([2.0, 8.0, 10.2, 11.8, 20.0, 35.0])
    # interface motions [x_c, y_c, th_c, x_s, r2_s, y_s, r1_s, th_s]
    rows = [(0, 3), (1, 5), (2, 7)] + ([(4,), (6,)] if attachment == "bolt" else [])
    B = np.zeros((len(rows), 8))
    for i, r in enumerate(rows):
        B[i, r[0]] = 1.0
        if len(r) == 2:
            B[i, r[1]] = -1.0
    H = _fbs_join(str2.frequency_response(cfs, w), str2.frequency_response(s3, w), B,
                  sens=[0, 1, 4, 5])
    Ht = str2.frequency_response(joined, w)
    for k in range(len(w)):
        assert np.max(np.abs(H[k] - Ht[k])) < 2e-3 * np.max(np.abs(Ht[k])), w[k]


def test_public_kinematic_maps(params):
    """top_face_map / sensor_rows: the bolt point and the accelerometer rows (public helpers)."""
    d = str2.str2_mdk(params)
    T = str2.top_face_map(d["c1"])
    assert T.shape == (3, 9)
    # a pure translation of Str2 in direction 1 moves the bolt point by the same amount
    q = np.zeros(9)
    q[[0, 4]] = 1.0
    assert np.allclose(T @ q, [1.0, 0.0, 0.0])
    # a rotation phi1 of mass #1 moves the top face by c1 along direction 1
    q = np.zeros(9)
    q[1] = 1.0
    assert T @ q == pytest.approx([d["c1"], 0.0, 0.0])
    rows = str2.sensor_rows(params, 2, cross_axis=False)
    assert rows.shape == (2, 9) and rows[0, 2] == 1.0 and rows[1, 6] == 1.0
    with pytest.raises(ValueError, match="direction must be 1 or 2"):
        str2.sensor_rows(params, 3)
    with pytest.raises(ValueError, match="c1 must be a finite height"):
        str2.top_face_map(float("nan"))


def test_orientation_rotates_the_attachment_only(rigid_params, bolted):
    """orientation=0 is today's result bit for bit; the bolt ties CFS (x, y) to R(angle) times Str2's (d1, d2)."""
    G0 = str2.str2_bolted_to_cfs(rigid_params, orientation=0.0)
    for X, Y in ((G0.A, bolted.A), (G0.B, bolted.B), (G0.C, bolted.C), (G0.D, bolted.D)):
        assert np.array_equal(np.asarray(X), np.asarray(Y))
    a0 = str2.str2_bolted_mdk(rigid_params)
    for ang in (0.4, math.pi / 2):
        a = str2.str2_bolted_mdk(rigid_params, orientation=ang)
        n_cfs = a["L"].shape[0] - len(a["keep"])
        E2 = np.hstack([np.zeros((len(a["keep"]), n_cfs)), np.eye(len(a["keep"]))])
        top = str2.top_face_map(a["str2"]["c1"])[:, a["keep"]] @ E2 @ a["L"]   # Str2 frame (d1, d2, twist)
        c, s = math.cos(ang), math.sin(ang)
        scale = np.max(np.abs(top))
        assert np.allclose(a["C_bc"][:2], np.array([[c, -s], [s, c]]) @ top[:2], atol=1e-12 * scale)
        assert np.allclose(a["C_bc"][2], top[2], atol=1e-12 * scale)
        assert not np.allclose(a["M"], a0["M"])
    # a half turn maps (d1, d2) -> (-d1, -d2): Str2 is symmetric under it, so the docked modes are the same
    # (the two A matrices are similar up to round-off in the constraint basis L; the lightly damped structural
    # eigenvalues are well conditioned, so 1e-7 relative is far above eps times their condition numbers)
    w0 = np.sort(np.abs(np.linalg.eigvals(np.asarray(bolted.A))))
    wpi = np.sort(np.abs(np.linalg.eigvals(np.asarray(str2.str2_bolted_to_cfs(rigid_params, orientation=math.pi).A))))
    assert np.allclose(wpi, w0, rtol=1e-7)
    with pytest.raises(ValueError, match="orientation"):
        str2.str2_bolted_mdk(rigid_params, orientation=float("nan"))


# --- the compliant bolt and the thesis's fixtures (issues 14, 15) ----------------------------
def test_compliant_bolt_tends_to_the_rigid_bolt(params, rigid_params):
    """Bolt compliance -> 0 (stiffness -> infinity) gives the rigid bolt's modes; the calibrated
    joint puts the Str2 mode at the combined experiment's 11.0 rad/s (5.6)."""
    w_rigid = str2.bolted_flexible_mode(rigid_params, damped=False)
    prev = None
    for k in (1e3, 1e5, 1e7):
        p = copy.deepcopy(params)
        p["bolt"]["rotational_stiffness"] = k
        w = str2.bolted_flexible_mode(p, damped=False)
        assert w < w_rigid
        if prev is not None:
            assert abs(w - w_rigid) < abs(prev - w_rigid) / 10   # error ~ 1/k
        prev = w
    assert prev == pytest.approx(w_rigid, rel=1e-5)
    # a compliant joint calibrated by a least-squares fit (stopping tolerances ~1e-8 in x) puts the mode
    # far inside the 3 % target tolerance of 11.0 rad/s (the committed Str2 keeps the rigid bolt)
    soft = copy.deepcopy(params)
    soft["bolt"]["rotational_stiffness"] = 100.0
    soft, fits = str2.calibrate_fixtures(soft)
    assert len(fits) == len(str2.FIXTURE_CALIBRATION)
    assert str2.bolted_flexible_mode(soft, damped=False) == pytest.approx(11.0, rel=1e-4)
    k, c = str2.bolt_rotational_stiffness(soft)
    assert c == pytest.approx(soft["bolt"]["loss_factor"] * k / soft["bolt"]["loss_reference_frequency"])
    assert str2.bolt_rotational_stiffness(rigid_params) == (None, 0.0)
    bad = copy.deepcopy(params)
    bad["bolt"]["rotational_stiffness"] = -1.0
    with pytest.raises(ValueError, match="rotational_stiffness"):
        str2.bolt_rotational_stiffness(bad)


def _long_wire(params, L):
    p = copy.deepcopy(params)
    p["thesis_fixtures"]["1"]["wire_length"] = L
    return p


def test_thesis_case1_wire_follows_the_pendulum_law(params):
    """The Case-1 suspension's swing mode follows sqrt(g/L) as the wire gets long (the flexure's
    stiffness and Str2's own length become negligible)."""
    g = params["gravity"]
    errs = []
    for L in (1e3, 1e4, 1e5):
        p = _long_wire(params, L)
        p["connectors"]["o_ring_flexure_thesis"]["axial_stiffness"] = 1e-9
        p["wire"]["damping"] = 0.0            # a 0.01 rad/s swing would be overdamped by the air/wire terms
        p["air_damping"]["value"] = 0.0
        w0 = math.sqrt(g / L)
        modes = str2.case_modes(1, 0.0, 2, p, band=(0.3 * w0, 3 * w0), fixture="thesis")
        sw = [m["omega"] for m in modes if m["direction"] == 2]
        assert len(sw) == 1
        errs.append(abs(sw[0] / w0 - 1))
    assert errs[-1] < 1e-3 and errs[0] > errs[1] > errs[2]      # converges to the law


def test_thesis_fixtures_calibrated_to_table_5_5(params):
    """The thesis's Case 1 has its low modes at Table 5.5's 0.113 / 0.085 rad/s, below the 0.1 Hz
    start of the chirp; today's Case 1 has its swing mode inside the band."""
    for d, w_t in ((1, 0.113), (2, 0.085)):
        low = [m["omega"] for m in str2.case_modes(1, 0.0, d, params, band=(0.02, 0.6), fixture="thesis")]
        assert min(abs(np.array(low) - w_t)) / w_t < 0.01
        today = [m["omega"] for m in str2.case_modes(1, 0.0, d, params, band=(0.02, 0.6))]
        assert all(abs(w - w_t) / w_t > 0.5 for w in today)
    chirp_start = 2 * np.pi * 0.1
    wl = [m["omega"] for m in str2.case_modes(1, 0.0, 1, params, band=(0.01, chirp_start), fixture="thesis")
          if m["direction"] in (1, 2)]
    assert wl and max(wl) < chirp_start


def test_rigid_rod_limit_gives_todays_case2(params):
    """The thesis's Case-2 rod with a rigid coupling and no mass of its own is today's rod."""
    p = copy.deepcopy(params)
    rod = p["connectors"]["threaded_rod_thesis"]
    rod.update({k: v for k, v in p["connectors"]["threaded_rod"].items() if k != "note"})
    rod["mass"] = 0.0
    for d in (1, 2):
        a = str2.str2_case_truth(2, 0.0, d, p, fixture="thesis")
        b = str2.str2_case_truth(2, 0.0, d, p)
        w = np.array([2.0, 11.0, 40.0])
        assert np.allclose(str2.frequency_response(a, w), str2.frequency_response(b, w), rtol=1e-12, atol=0)
    # and the compliant, massive coupling changes what the sensors see at mass #1
    w = np.array([5.0, 30.0])
    Ht = str2.frequency_response(str2.str2_case_truth(2, 0.0, 1, params, fixture="thesis"), w)
    Hr = str2.frequency_response(str2.str2_case_truth(2, 0.0, 1, params), w)
    assert np.max(np.abs(Ht[:, 0] / Ht[:, 2] - Hr[:, 0] / Hr[:, 2]) / np.abs(Hr[:, 0] / Hr[:, 2])) > 1e-3


def test_case1_excitation_location_override(params):
    """5.5.2 (mass #2) and 5.6.1 ("mass #1") readings of Case 1: the connector moves."""
    assert str2.case_spec(1, params)["exciter_at"] == 2
    assert str2.case_spec(1, params, exciter_at=1)["exciter_at"] == 1
    assert str2.case_spec(1, params, "thesis")["wire_length"] == params["thesis_fixtures"]["1"]["wire_length"]
    w = np.array([3.0, 8.0])
    H2 = str2.frequency_response(str2.str2_case_truth(1, 0.0, 1, params, fixture="thesis"), w)
    H1 = str2.frequency_response(str2.str2_case_truth(1, 0.0, 1, params, fixture="thesis", exciter_at=1), w)
    assert not np.allclose(H1, H2)
    with pytest.raises(ValueError, match="fixture must be one of"):
        str2.case_spec(1, params, "modern")
    with pytest.raises(ValueError, match="exciter_at must be mass 1 or 2"):
        str2.case_spec(1, params, exciter_at=3)


def test_calibrate_fixtures_reports_its_fits(params):
    p, fits = str2.calibrate_fixtures(params)
    # the committed bolt is rigid (rotational_stiffness None): its group is skipped, the fixture groups fitted
    assert params["bolt"]["rotational_stiffness"] is None and p["bolt"]["rotational_stiffness"] is None
    groups = [g for g in str2.FIXTURE_CALIBRATION if "str2:bolt.rotational_stiffness" not in g[0]]
    assert len(fits) == len(groups)
    assert all(f.converged for f in fits)
    for (names, _), f in zip(groups, fits):
        assert len(f.values) == len(names)


def test_varied_parameters_scale_mass_damping_and_stiffness(params):
    """Factors 1 give the committed Str2; the mass factor moves the blocks and the total by the
    blocks' mass only; the damping factor scales both strip coefficients; thickness goes through
    scaled_strips (bending stiffness ~ t^3: the clamped mode rises with it)."""
    same = str2.varied_parameters(params)
    assert str2.mass_budget(same)["total"] == pytest.approx(str2.mass_budget(params)["total"], rel=1e-12)
    blocks = sum(b["mass"] for b in params["blocks"])
    heavy = str2.varied_parameters(params, mass_factor=1.5)
    assert str2.mass_budget(heavy)["total"] == pytest.approx(str2.mass_budget(params)["total"] + 0.5 * blocks,
                                                             rel=1e-12)
    damp = str2.varied_parameters(params, damping_factor=0.25)
    for key in ("beta_dir1", "beta_dir2"):
        assert damp["strips"][key] == pytest.approx(0.25 * params["strips"][key], rel=1e-15)
    w0 = str2.clamped_modes(params, damped=False)["dir1"][0]
    w1 = str2.clamped_modes(str2.varied_parameters(params, thickness_factor=1.1), damped=False)["dir1"][0]
    assert w1 > w0
    assert params["blocks"][0]["mass"] == str2.load_parameters()["blocks"][0]["mass"]   # input untouched
    for bad in (0.0, -1.0, float("nan"), True):
        with pytest.raises(ValueError, match="factor"):
            str2.varied_parameters(params, mass_factor=bad)
